//! The stable inverse's Newton iteration on the multiple-shooting point ([`super::shooting`]):
//! Gauss–Newton steps damped by Marquardt's μ (on the force steps relative to each stage's
//! diagonal, on the state steps as μ·D², D the merit's defect scaling), a step accepted when
//! it lowers the merit, μ then lowered by the gain ratio (by up to 10) and raised by Nielsen's
//! ν after a rejected one. Converged when the replay of the forces (one open-loop run from the
//! start, the run `simulate --forces` repeats) tracks the path within the tolerance; the
//! replay is tried once the point's own tip is within it, or when the iteration stalls.

use super::shooting::{Figures, Linearized, Point};
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::inverse::horizon::levenberg_marquardt::{LmContext, MU_MAX, MU_MIN, Tracking};
use crate::inverse::horizon::outcome::Stop;
use crate::inverse::horizon::problem::{Problem, Run};
use crate::simulate::SimError;

/// Marquardt's initial μ of the Newton steps.
pub const NEWTON_DAMPING: f64 = 1e-4;

/// How a Newton solve ended: the replay of its final forces and why it stopped.
pub(crate) struct Ended {
    pub(crate) run: Run,
    pub(crate) stop: Stop,
    pub(crate) failure: Option<SimError>,
}

/// The tip error, in tracking tolerances, beyond which a run is far from the path: 100 (1 mm
/// on Table 2). A Newton step that lowers the merit by less than [`FAR_DECREASE`] while the
/// point is that far ends the Newton solve (stalled: the start is outside the linearization's
/// reach), and a run that far is not refined.
pub const NEAR: f64 = 100.0;
/// See [`NEAR`]: ½.
pub const FAR_DECREASE: f64 = 0.5;
/// The Newton solve's iteration cap (at each substep level; at most the scene's
/// `solver.stable_max_iterations`): 12. Newton converges in 2–5 where it converges
/// (docs/stable.md).
pub const NEWTON_CAP: usize = 12;

/// The largest tip error of a point's states on the measured rows of `t` \[m\].
fn point_error(problem: &Problem, point: &Point, t: &Tracking) -> f64 {
    problem.tracking_error_at(&point.states, t.first, t.last)
}

/// The open-loop replay of the point's forces at the problem's substeps, recorded.
fn replay(problem: &Problem, ctx: &mut LmContext, point: &Point) -> (Run, Option<SimError>) {
    ctx.out.rollouts += 1;
    let mut stepper = GeneralizedAlpha::new(ctx.rho_inf);
    problem.open_loop(&mut stepper, &point.forces, problem.substeps, true)
}

/// Marquardt's μ and Nielsen's ν of the iteration.
struct Damping {
    mu: f64,
    nu: f64,
}

/// The damped steps from `point` about `lin`: the step at the current μ, μ raised after each
/// rejected one (Nielsen), until one lowers the merit, or μ exceeds [`MU_MAX`]; the accepted
/// point with its figures, μ lowered by the gain ratio.
fn damped_step(
    problem: &Problem,
    ctx: &mut LmContext,
    point: &Point,
    figures: &Figures,
    lin: &Linearized,
    damping: &mut Damping,
) -> Option<(Point, Figures)> {
    while damping.mu <= MU_MAX {
        let policy = lin.solve(problem, figures, damping.mu);
        if let Some(policy) = policy {
            ctx.out.rollouts += 1;
            let mut trial = point.stepped(&policy, &figures.space);
            let trial = trial.shoot(problem, ctx.rho_inf).ok().map(|_| trial);
            if let Some(trial) = trial {
                let f = Figures::of(problem, &trial);
                if f.merit.is_finite() && f.merit < figures.merit {
                    let predicted = figures.merit - policy.model_cost;
                    let gain = if predicted > 0.0 {
                        (figures.merit - f.merit) / predicted
                    } else {
                        0.0
                    };
                    let shrink = (0.1f64).max(1.0 - (2.0 * gain - 1.0).powi(3));
                    damping.mu = (damping.mu * shrink).max(MU_MIN);
                    damping.nu = 2.0;
                    return Some((trial, f));
                }
            }
        }
        damping.mu *= damping.nu;
        damping.nu *= 2.0;
    }
    None
}

/// Newton from `point` at the problem's substeps under the tracking rule `t` (its stall
/// fraction the relative merit decrease below which it has stalled), at most the context's
/// cap of iterations; counts iterations and shooting passes (as rollouts) in the outcome and
/// its accepted merits in `costs`. Stalled when a step lowers the merit by less than
/// [`FAR_DECREASE`] while the point's tip is more than [`NEAR`] tolerances off the path.
pub(crate) fn newton(
    problem: &Problem,
    ctx: &mut LmContext,
    mut point: Point,
    t: Tracking,
) -> Ended {
    ctx.out.rollouts += 1;
    if let Err(e) = point.shoot(problem, ctx.rho_inf) {
        let (run, _) = replay(problem, ctx, &point);
        return Ended {
            run,
            stop: Stop::Failed,
            failure: Some(e),
        };
    }
    let mut figures = Figures::of(problem, &point);
    ctx.out.costs.clear();
    ctx.out.costs.push(figures.merit);
    let mut stop = Stop::IterationCap;
    let mut damping = Damping {
        mu: NEWTON_DAMPING,
        nu: 2.0,
    };
    for _ in 0..ctx.cap {
        let Some(lin) = Linearized::at(problem, &point, &figures, ctx.coefficients) else {
            stop = Stop::Stalled;
            break;
        };
        ctx.out.iterations += 1;
        let Some((next, f)) = damped_step(problem, ctx, &point, &figures, &lin, &mut damping)
        else {
            (ctx.progress)(ctx.out.iterations, figures.merit);
            stop = Stop::Stalled;
            break;
        };
        let rel = (figures.merit - f.merit) / figures.merit;
        (point, figures) = (next, f);
        ctx.out.costs.push(figures.merit);
        (ctx.progress)(ctx.out.iterations, figures.merit);
        let error = point_error(problem, &point, &t);
        let stalled = rel < t.stall || (error > NEAR * t.tolerance && rel < FAR_DECREASE);
        if stalled || error <= t.tolerance {
            let (run, failure) = replay(problem, ctx, &point);
            let tracks = problem.tracking_error(&run, t.first, t.last) <= t.tolerance;
            if failure.is_none() && (tracks || stalled) {
                let stop = if tracks {
                    Stop::Converged
                } else {
                    Stop::Stalled
                };
                return Ended {
                    run,
                    stop,
                    failure: None,
                };
            }
        }
    }
    let (run, failure) = replay(problem, ctx, &point);
    Ended {
        run,
        stop: if failure.is_some() {
            Stop::Failed
        } else {
            stop
        },
        failure,
    }
}
