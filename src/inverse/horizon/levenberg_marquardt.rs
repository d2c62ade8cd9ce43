//! Levenberg–Marquardt on the whole-horizon problem ([`super`], "Iteration and stopping
//! rule"): each step the Riccati recursion's policy ([`super::riccati`]) at Marquardt's damping
//! μ, tried as a closed-loop run on the simulator, accepted only if the cost decreases, μ set
//! by Nielsen's rule.

use super::problem::{Problem, Run, norm2};
use super::riccati::Lq;
use super::{HorizonOutcome, MU_INITIAL, MU_MAX, MU_MIN, Regularization, Stop};
use crate::integrate::State;
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::simulate::SimError;

/// What one Levenberg–Marquardt solve returns.
pub(super) struct Lm {
    /// The run at the final forces (partial if the first rollout failed).
    pub(super) run: Run,
    /// Iterations (Jacobians formed).
    pub(super) iterations: usize,
    /// The failure of the first rollout, if it failed.
    pub(super) failure: Option<SimError>,
}

impl Problem<'_> {
    /// Levenberg–Marquardt from `forces` (updated in place) at `self.substeps`, ending at a
    /// relative decrease below `tolerance`, when stalled, or after `cap` iterations; sets
    /// `out.costs` (the accepted costs), `out.stop`, and counts iterations and rollouts in
    /// `out`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn levenberg_marquardt(
        &self,
        stepper: &mut GeneralizedAlpha,
        forces: &mut Vec<[f64; 2]>,
        tolerance: f64,
        cap: usize,
        coefficients: [f64; 4],
        out: &mut HorizonOutcome,
        progress: &mut dyn FnMut(usize, f64),
    ) -> Lm {
        let k = self.substeps;
        let (mut run, failure) = self.open_loop(stepper, forces, k, true);
        out.rollouts += 1;
        if failure.is_some() {
            return Lm {
                run,
                iterations: 0,
                failure,
            };
        }
        let mut r = self.residual(&run);
        let mut cost = norm2(&r);
        out.costs.clear();
        out.costs.push(cost);
        let mut mu = MU_INITIAL;
        let mut nu = 2.0;
        let mut it = 0;
        out.stop = Stop::IterationCap;
        'outer: while it < cap {
            let Some(lin) = self.linearize(&run, &r, coefficients) else {
                out.stop = Stop::Stalled;
                break;
            };
            it += 1;
            out.iterations += 1;
            let lq = Lq {
                maps: &lin.maps,
                tips: &lin.tips,
                weights: self.weights,
                penalty: &lin.penalty,
                smooth: self.regularization == Regularization::Smooth,
            };
            loop {
                let policy = lq.solve(mu);
                let predicted = policy.as_ref().map_or(0.0, |p| p.predicted);
                let accepted = policy.and_then(|pol| {
                    // The closed-loop forward run (see `riccati`), stopped as soon as its cost
                    // exceeds the current one.
                    let mut control = |j: usize, s: &State, prev: [f64; 2]| {
                        let z = self.deviation(&lin, &run, j, s, prev);
                        let kz = &pol.gains[j] * z;
                        let (fb, ff) = (run.forces[j], pol.feedforward[j]);
                        [fb[0] + ff[0] + kz[0], fb[1] + ff[1] + kz[1]]
                    };
                    let (tr, fail) = self.rollout(stepper, &mut control, k, true, Some(cost));
                    out.rollouts += 1;
                    if fail.is_some() {
                        return None;
                    }
                    let rt = self.residual(&tr);
                    let ct = norm2(&rt);
                    (ct.is_finite() && ct < cost).then_some((tr, rt, ct))
                });
                match accepted {
                    Some((tr, rt, ct)) => {
                        let rel = (cost - ct) / cost;
                        let gain = if predicted > 0.0 {
                            (cost - ct) / predicted
                        } else {
                            0.0
                        };
                        run = tr;
                        r = rt;
                        cost = ct;
                        out.costs.push(cost);
                        // Nielsen's update: shrink μ by up to 3 as the gain ratio nears 1.
                        mu =
                            (mu * (1.0 / 3.0f64).max(1.0 - (2.0 * gain - 1.0).powi(3))).max(MU_MIN);
                        nu = 2.0;
                        progress(out.iterations, cost);
                        match self.tracking {
                            // The stable inverse: converged when the path is tracked to
                            // the tolerance, stalled when the cost stops falling before.
                            Some((tol, a, b)) => {
                                if self.tracking_error(&run, a, b) <= tol {
                                    out.stop = Stop::Converged;
                                    break 'outer;
                                }
                                if rel < tolerance {
                                    out.stop = Stop::Stalled;
                                    break 'outer;
                                }
                            }
                            None => {
                                if rel < tolerance {
                                    out.stop = Stop::Converged;
                                    break 'outer;
                                }
                            }
                        }
                        break;
                    }
                    None => {
                        mu *= nu;
                        nu *= 2.0;
                        if mu > MU_MAX {
                            out.stop = Stop::Stalled;
                            progress(out.iterations, cost);
                            break 'outer;
                        }
                    }
                }
            }
        }
        forces.clone_from(&run.forces);
        Lm {
            run,
            iterations: it,
            failure: None,
        }
    }
}
