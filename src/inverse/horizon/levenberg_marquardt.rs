//! Levenberg–Marquardt on the least-squares problem ([`super`], "Iteration and stopping
//! rule"): each step the Riccati recursion's policy ([`super::riccati`]) at Marquardt's damping
//! μ, tried as a closed-loop run on the simulator, accepted only if the cost decreases, μ set
//! by Nielsen's rule. Shared by the whole-horizon and the stable inverse, which differ in their
//! stopping [`Rule`].

use super::outcome::{HorizonOutcome, Stop};
use super::problem::{Linear, Problem, Run, norm2};
use super::riccati::{Lq, Policy};
use super::spec::Regularization;
use crate::integrate::State;
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::simulate::SimError;

/// Initial Marquardt damping μ (relative to diag(JᵀJ + WᵀW)).
pub const MU_INITIAL: f64 = 1e-4;
/// Smallest μ kept (below it the step is Gauss–Newton to rounding).
pub const MU_MIN: f64 = 1e-10;
/// μ beyond which no descent is left (stalled).
pub const MU_MAX: f64 = 1e8;

/// What a solve's Levenberg–Marquardt runs share: the stepper of their rollouts (and its
/// coefficients), ρ∞ for the self-check's stepper, the iteration cap of each run, the outcome
/// they fill and the progress callback.
pub(crate) struct LmContext<'p> {
    /// The rollouts' generalized-α stepper.
    pub(crate) stepper: GeneralizedAlpha,
    /// Its coefficients, for the linearization.
    pub(crate) coefficients: [f64; 4],
    /// ρ∞ of generalized-α.
    pub(crate) rho_inf: f64,
    /// The iteration cap of each run.
    pub(crate) cap: usize,
    /// The outcome so far.
    pub(crate) out: HorizonOutcome,
    /// `progress(k, cost)` after each iteration k.
    pub(crate) progress: &'p mut dyn FnMut(usize, f64),
}

impl<'p> LmContext<'p> {
    /// A context on a new generalized-α stepper of ρ∞ = `rho_inf`, `cap` iterations a run,
    /// filling `out`.
    pub(crate) fn new(
        rho_inf: f64,
        cap: usize,
        out: HorizonOutcome,
        progress: &'p mut dyn FnMut(usize, f64),
    ) -> LmContext<'p> {
        let stepper = GeneralizedAlpha::new(rho_inf);
        let coefficients = stepper.coefficients();
        LmContext {
            stepper,
            coefficients,
            rho_inf,
            cap,
            out,
            progress,
        }
    }
}

/// When an accepted step ends a Levenberg–Marquardt run (besides the cap, and μ beyond
/// [`MU_MAX`]: stalled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rule {
    /// The whole-horizon solver's: converged when the step lowers the cost by less than this
    /// fraction.
    Decrease(f64),
    /// The stable inverse's.
    Tracking(Tracking),
}

/// The stable inverse's stopping rule: converged when the step's run keeps the tip within
/// `tolerance` \[m\] of the path at the measured grid indices `first..=last`; stalled when it
/// lowers the cost by less than the fraction `stall` first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tracking {
    /// \[m\].
    pub(crate) tolerance: f64,
    /// The first grid index tracked.
    pub(crate) first: usize,
    /// The last grid index tracked.
    pub(crate) last: usize,
    /// The relative decrease below which the run has stalled.
    pub(crate) stall: f64,
}

impl Rule {
    /// How an accepted step with relative decrease `rel` and run `run` ends the iteration on
    /// `problem`, if it does.
    fn stop(self, problem: &Problem, run: &Run, rel: f64) -> Option<Stop> {
        match self {
            Rule::Tracking(t) => {
                if problem.tracking_error(run, t.first, t.last) <= t.tolerance {
                    Some(Stop::Converged)
                } else if rel < t.stall {
                    Some(Stop::Stalled)
                } else {
                    None
                }
            }
            Rule::Decrease(tolerance) => (rel < tolerance).then_some(Stop::Converged),
        }
    }
}

/// What one Levenberg–Marquardt solve returns.
pub(crate) struct Lm {
    /// The run at the final forces (partial if the first rollout failed).
    pub(crate) run: Run,
    /// Iterations (Jacobians formed).
    pub(crate) iterations: usize,
    /// The failure of the first rollout, if it failed.
    pub(crate) failure: Option<SimError>,
}

/// The iteration's current point: its run, residuals and cost \[m²\], Marquardt's μ and
/// Nielsen's ν.
struct Point {
    run: Run,
    r: Vec<f64>,
    cost: f64,
    mu: f64,
    nu: f64,
}

impl Point {
    /// Moves to an accepted trial (its run, residuals and cost) whose linear model predicted
    /// the decrease `predicted` \[m²\], shrinking μ by up to 3 as the gain ratio nears 1
    /// (Nielsen's update); the relative decrease.
    fn accept(&mut self, trial: (Run, Vec<f64>, f64), predicted: f64) -> f64 {
        let (tr, rt, ct) = trial;
        let rel = (self.cost - ct) / self.cost;
        let gain = if predicted > 0.0 {
            (self.cost - ct) / predicted
        } else {
            0.0
        };
        self.run = tr;
        self.r = rt;
        self.cost = ct;
        self.mu = (self.mu * (1.0 / 3.0f64).max(1.0 - (2.0 * gain - 1.0).powi(3))).max(MU_MIN);
        self.nu = 2.0;
        rel
    }
}

impl Problem<'_> {
    /// Levenberg–Marquardt from `forces` (updated in place) at `self.substeps`, ending by
    /// `rule`, when stalled, or after the context's cap of iterations; sets the outcome's
    /// `costs` (the accepted costs) and `stop`, and counts iterations and rollouts in it.
    pub(crate) fn levenberg_marquardt(
        &self,
        ctx: &mut LmContext,
        forces: &mut Vec<[f64; 2]>,
        rule: Rule,
    ) -> Lm {
        let (run, failure) = self.open_loop(&mut ctx.stepper, forces, self.substeps, true);
        ctx.out.rollouts += 1;
        if failure.is_some() {
            return Lm {
                run,
                iterations: 0,
                failure,
            };
        }
        let r = self.residual(&run);
        let cost = norm2(&r);
        ctx.out.costs.clear();
        ctx.out.costs.push(cost);
        let mut point = Point {
            run,
            r,
            cost,
            mu: MU_INITIAL,
            nu: 2.0,
        };
        let mut it = 0;
        ctx.out.stop = Stop::IterationCap;
        while it < ctx.cap {
            let Some(lin) = self.linearize(&point.run, &point.r, ctx.coefficients) else {
                ctx.out.stop = Stop::Stalled;
                break;
            };
            it += 1;
            ctx.out.iterations += 1;
            if let Some(stop) = self.iterate(ctx, &lin, &mut point, rule) {
                ctx.out.stop = stop;
                break;
            }
        }
        forces.clone_from(&point.run.forces);
        Lm {
            run: point.run,
            iterations: it,
            failure: None,
        }
    }

    /// One iteration about the linearization `lin` of `point`: damped steps, μ raised after
    /// each rejected one, until one is accepted; how the run ends there, if it does.
    fn iterate(
        &self,
        ctx: &mut LmContext,
        lin: &Linear,
        point: &mut Point,
        rule: Rule,
    ) -> Option<Stop> {
        let lq = Lq {
            maps: &lin.maps,
            tips: &lin.tips,
            weights: self.weights,
            penalty: &lin.penalty,
            smooth: self.regularization == Regularization::Smooth,
            defects: &[],
            state_damping: &[],
        };
        loop {
            let policy = lq.solve(point.mu);
            let predicted = policy.as_ref().map_or(0.0, |p| p.predicted);
            let accepted = policy.and_then(|pol| self.trial(ctx, lin, point, &pol));
            match accepted {
                Some(trial) => {
                    let rel = point.accept(trial, predicted);
                    ctx.out.costs.push(point.cost);
                    (ctx.progress)(ctx.out.iterations, point.cost);
                    return rule.stop(self, &point.run, rel);
                }
                None => {
                    point.mu *= point.nu;
                    point.nu *= 2.0;
                    if point.mu > MU_MAX {
                        (ctx.progress)(ctx.out.iterations, point.cost);
                        return Some(Stop::Stalled);
                    }
                }
            }
        }
    }

    /// The closed-loop forward run of `policy` about `point` (see [`super::riccati`]), stopped
    /// as soon as its cost exceeds the point's: its run, residuals and cost if it is lower.
    fn trial(
        &self,
        ctx: &mut LmContext,
        lin: &Linear,
        point: &Point,
        policy: &Policy,
    ) -> Option<(Run, Vec<f64>, f64)> {
        let run = &point.run;
        let mut control = |j: usize, s: &State, prev: [f64; 2]| {
            let z = self.deviation(lin, run, j, s, prev);
            let kz = &policy.gains[j] * z;
            let (fb, ff) = (run.forces[j], policy.feedforward[j]);
            [fb[0] + ff[0] + kz[0], fb[1] + ff[1] + kz[1]]
        };
        let k = self.substeps;
        let (tr, fail) = self.rollout(&mut ctx.stepper, &mut control, k, true, Some(point.cost));
        ctx.out.rollouts += 1;
        if fail.is_some() {
            return None;
        }
        let rt = self.residual(&tr);
        let ct = norm2(&rt);
        (ct.is_finite() && ct < point.cost).then_some((tr, rt, ct))
    }
}
