//! The stable inverse's loop ([`solve`], module docs of [`super`], "Method"): one phase of the
//! shared Levenberg–Marquardt iteration at the solver's substeps under the tracking rule, then
//! the self-check, and the solve again at twice the substeps while it exceeds its target.

use super::newton::{NEAR, NEWTON_CAP, newton};
use super::settings::{
    CONTINUATION, MAX_SUBSTEP_FACTOR, SELF_CHECK_TARGET, Settings, TRACKING_TOLERANCE,
};
use super::shooting::Point;
use super::windows::{Windows, fitted};
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::inverse::error::InverseError;
use crate::inverse::horizon::continuation::{continuation_windows, solve_prefixes};
use crate::inverse::horizon::levenberg_marquardt::{LmContext, Rule, Tracking};
use crate::inverse::horizon::outcome::{HorizonOutcome, Stop};
use crate::inverse::horizon::problem::{Problem, Run};
use crate::inverse::horizon::settings::COARSE_TOLERANCE;
use crate::inverse::horizon::setup::Setup;
use crate::inverse::horizon::spec::Spec;
use crate::model::Model;
use crate::rigid::RigidRow;
use crate::simulate::SimError;
use crate::trajectory::Trajectory;

/// The result of a stable solve.
#[derive(Clone, Debug)]
pub struct StableOutcome {
    /// The solve: rows on the whole extended grid (t_0 = −n_pre·Δt), its figures.
    pub horizon: HorizonOutcome,
    /// The windows and the zeros.
    pub windows: Windows,
    /// T_pre and T_post as used: whole grid steps n_pre·Δt, n_post·Δt \[s\].
    pub actuation: [f64; 2],
    /// The solve's wall time over the wall time of one replay of its own forces at its
    /// substeps (measured after the solve, in the same process).
    pub replays: f64,
    /// The method whose answer this is.
    pub method: Method,
}

/// The method of a stable solve's answer (module docs of [`super`], "Method").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The simultaneous (multiple-shooting) Newton solve.
    Newton,
    /// The single-shooting Levenberg–Marquardt fallback.
    LevenbergMarquardt,
}

impl Method {
    /// Its name in the summary (`stable.method`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Newton => "newton",
            Method::LevenbergMarquardt => "levenberg-marquardt",
        }
    }
}

/// Solves the stable inverse on `model` along `trajectory`; `progress(k, cost)` after each
/// iteration k. The windows' error (the zeros at t = 0 not computable) is the outcome's
/// failure.
pub fn solve(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<StableOutcome, InverseError> {
    let clock = std::time::Instant::now();
    let w = fitted(model, trajectory, settings)?;
    let spec = settings.spec([w.pre, w.post]);
    let (out, method) = solve_problem(model, trajectory, &settings, &spec, progress);
    let solve_wall = clock.elapsed().as_secs_f64();
    let first = out.inverse.rows.first().map_or(0.0, |r| r.t);
    let last = out.inverse.rows.last().map_or(0.0, |r| r.t);
    // Whole grid steps, n·Δt (the rows' own times carry the rounding of T + n·Δt).
    let dt = crate::time_grid::TimeGrid::new(settings.duration, settings.steps).dt();
    let actuation = [
        ((-first).max(0.0) / dt).round() * dt,
        ((last - settings.duration).max(0.0) / dt).round() * dt,
    ];
    // One replay of the forces found at the solver's substeps, timed (its cost unit).
    let forces: Vec<[f64; 2]> = out.inverse.rows.iter().skip(1).map(|r| r.f).collect();
    let replays = match replay_wall(model, trajectory, &spec, settings.rho_inf, &forces) {
        Some(r) if r > 0.0 => solve_wall / r,
        _ => f64::NAN,
    };
    Ok(StableOutcome {
        horizon: out,
        windows: w,
        actuation,
        replays,
        method,
    })
}

/// The solve of the problem `spec` (the windows fixed): rows on the whole extended grid, and
/// the method that gave them: the Newton solve ([`newton_path`]), and where it does not
/// converge, the single-shooting Levenberg–Marquardt ([`lm_path`]), whose answer is kept if
/// it tracks the path more closely.
fn solve_problem(
    model: &Model,
    trajectory: &Trajectory,
    settings: &Settings,
    spec: &Spec,
    progress: &mut dyn FnMut(usize, f64),
) -> (HorizonOutcome, Method) {
    let mut out = HorizonOutcome::new(settings.substeps);
    let Setup {
        mut problem,
        rigid,
        back,
        ahead,
        n_pre,
    } = match Problem::set_up(model, trajectory, spec) {
        Ok(s) => s,
        Err(e) => {
            out.inverse.failure = Some(e);
            return (out, Method::Newton);
        }
    };
    let first = n_pre - back.len();
    let mut rows = back;
    rows.extend(rigid);
    rows.extend(ahead);
    let reach = model.geometry.l1 + model.geometry.l2;
    let targets = Targets {
        tracking: Tracking {
            tolerance: TRACKING_TOLERANCE * reach,
            first: n_pre,
            last: n_pre + settings.steps,
            stall: settings.tolerance,
        },
        self_check: SELF_CHECK_TARGET * reach.max(1.0),
        max_substeps: MAX_SUBSTEP_FACTOR * settings.substeps,
        grid: first..first + rows.len(),
    };
    let cap = settings.max_iterations.min(NEWTON_CAP);
    let mut ctx = LmContext::new(settings.rho_inf, cap, out, progress);
    let run = newton_path(&mut problem, &mut ctx, &rows[first..], &targets);
    let (mut run, mut method) = (run, Method::Newton);
    if ctx.out.stop != Stop::Converged {
        let (newton_out, newton_substeps) = (ctx.out.clone(), problem.substeps);
        ctx.out.stop = Stop::IterationCap;
        ctx.out.refined_difference = None;
        ctx.out.refined_tip_error = None;
        ctx.out.inverse.failure = None;
        ctx.cap = settings.max_iterations;
        problem.substeps = settings.substeps;
        let lm = lm_path(&mut problem, &mut ctx, n_pre, settings.steps, &targets);
        let t = &targets.tracking;
        let error = |r: &Run| problem.tracking_error(r, t.first, t.last);
        let newton_error = error(&run);
        let lm_better = lm
            .as_ref()
            .is_some_and(|r| newton_error.is_nan() || error(r) < newton_error);
        if let (true, Some(r)) = (lm_better, lm) {
            (run, method) = (r, Method::LevenbergMarquardt);
        } else {
            let (iterations, rollouts) = (ctx.out.iterations, ctx.out.rollouts);
            ctx.out = HorizonOutcome {
                iterations,
                rollouts,
                ..newton_out
            };
            problem.substeps = newton_substeps;
        }
    }
    ctx.out.substeps = problem.substeps;
    let forces = run.forces.clone();
    let mut out = ctx.out;
    out.finish(&problem, trajectory, &rows, &run, &forces, first);
    (out, method)
}

/// The Newton solve from the rigid motion ([`Point::rigid`]) and its self-check, refined at
/// twice the substeps while it exceeds its target ([`refine`]); the final run (its failure,
/// if any, in the outcome).
fn newton_path(
    problem: &mut Problem,
    ctx: &mut LmContext,
    rows: &[RigidRow],
    targets: &Targets,
) -> Run {
    let ended = newton(problem, ctx, Point::rigid(problem, rows), targets.tracking);
    ctx.out.stop = ended.stop;
    if let Some(e) = ended.failure {
        ctx.out.inverse.failure = Some(e.into());
        return ended.run;
    }
    refine(
        problem,
        ctx,
        ended.run,
        targets,
        &mut |problem, ctx, run| {
            let ended = newton(problem, ctx, Point::of_run(run), targets.tracking);
            (ended.run, ended.stop, ended.failure)
        },
    )
}

/// The single-shooting Levenberg–Marquardt from the rigid forces ([`start_forces`]) under the
/// tracking rule, and its self-check, refined as the Newton solve's; `None` if its first run
/// fails.
fn lm_path(
    problem: &mut Problem,
    ctx: &mut LmContext,
    n_pre: usize,
    steps: usize,
    targets: &Targets,
) -> Option<Run> {
    let rule = Rule::Tracking(targets.tracking);
    let mut forces = start_forces(problem, ctx, n_pre, steps, targets.tracking);
    let lm = problem.levenberg_marquardt(ctx, &mut forces, rule);
    if lm.failure.is_some() {
        return None;
    }
    Some(refine(
        problem,
        ctx,
        lm.run,
        targets,
        &mut |problem, ctx, run| {
            let mut forces = run.forces;
            let lm = problem.levenberg_marquardt(ctx, &mut forces, rule);
            let stop = if lm.failure.is_some() {
                Stop::Failed
            } else {
                ctx.out.stop
            };
            (lm.run, stop, lm.failure)
        },
    ))
}

/// The forces the solve's phase starts from: the rigid reference, or where its open loop
/// fails, the continuation's from it ([`continuation`]; the prefixes of the `steps` m-step
/// path after the n_pre grid steps of the window before it, at the solver's substeps, each
/// ending by the `tracking` rule with the coarse phase's stall).
fn start_forces(
    problem: &Problem,
    ctx: &mut LmContext,
    n_pre: usize,
    steps: usize,
    tracking: Tracking,
) -> Vec<[f64; 2]> {
    let mut forces = problem.reference.clone();
    let windows = continuation(problem, ctx, &forces);
    let prefixes: Vec<usize> = continuation_windows(steps, windows)
        .into_iter()
        .map(|w| n_pre + w)
        .collect();
    let coarse = Rule::Tracking(Tracking {
        stall: COARSE_TOLERANCE,
        ..tracking
    });
    let k = problem.substeps;
    solve_prefixes(problem, ctx, &mut forces, &prefixes, k, coarse);
    forces
}

/// The continuation windows of the solve: none (1) if the open loop of the reference
/// `forces` integrates, else [`CONTINUATION`].
///
/// The open loop of the rigid forces over the whole extended grid can fail where nothing
/// restores a drift (PP, both joints free translations, with the aligned hub's
/// configurational force: d2 passes L2 in the post-window): then the growing prefixes are
/// solved first, each from the last, as the horizon's continuation.
fn continuation(problem: &Problem, ctx: &mut LmContext, forces: &[[f64; 2]]) -> usize {
    let mut probe = GeneralizedAlpha::new(ctx.rho_inf);
    let (_, fail) = problem.open_loop(&mut probe, forces, problem.substeps, false);
    ctx.out.rollouts += 1;
    if fail.is_some() { CONTINUATION } else { 1 }
}

/// What the self-check holds the solve to: the tracking rule, the self-check's target \[m\],
/// the most substeps and the grid indices of the rows.
struct Targets {
    tracking: Tracking,
    self_check: f64,
    max_substeps: usize,
    grid: std::ops::Range<usize>,
}

/// A solve again from a run at the problem's (doubled) substeps: its run, stop and failure.
type Again<'f> = dyn FnMut(&mut Problem, &mut LmContext, Run) -> (Run, Stop, Option<SimError>) + 'f;

/// The self-check of `run`, and while it exceeds its target, the solve `again` at twice the
/// substeps from it, up to the most substeps; the last run. A run far from the path (beyond
/// [`NEAR`] tracking tolerances) is not refined: finer substeps cannot make it an answer,
/// and each doubling costs as much as all before.
fn refine(
    problem: &mut Problem,
    ctx: &mut LmContext,
    mut run: Run,
    targets: &Targets,
    again: &mut Again,
) -> Run {
    let t = targets.tracking;
    let mut k = problem.substeps;
    loop {
        let grid = targets.grid.clone();
        let path = t.first..=t.last;
        let refined = problem.refined_difference(ctx.rho_inf, &run, &run.forces, k, grid, path);
        ctx.out.refined_difference = refined.map(|r| r.difference);
        ctx.out.refined_tip_error = refined.map(|r| r.tip_error);
        ctx.out.rollouts += 1;
        let within = refined.is_some_and(|r| r.difference <= targets.self_check);
        let useful = problem.tracking_error(&run, t.first, t.last) <= NEAR * t.tolerance;
        if within || !useful || 2 * k > targets.max_substeps {
            break;
        }
        k *= 2;
        problem.substeps = k;
        let (next, stop, failure) = again(problem, ctx, run);
        ctx.out.stop = stop;
        run = next;
        if let Some(e) = failure {
            ctx.out.stop = Stop::Failed;
            ctx.out.inverse.failure = Some(e.into());
            break;
        }
    }
    run
}

/// The wall time \[s\] of one open-loop run of `forces` (all the held forces of the problem
/// `spec`, windows included) at its substeps on generalized-α of ρ∞ = `rho_inf`, the set-up
/// not counted: the cost unit of a solve. `None` if the problem cannot be set up or the run
/// fails.
fn replay_wall(
    model: &Model,
    trajectory: &Trajectory,
    spec: &Spec,
    rho_inf: f64,
    forces: &[[f64; 2]],
) -> Option<f64> {
    let setup = Problem::set_up(model, trajectory, spec).ok()?;
    if forces.len() != setup.problem.unknowns() {
        return None;
    }
    let mut stepper = GeneralizedAlpha::new(rho_inf);
    let clock = std::time::Instant::now();
    let (_, fail) = setup
        .problem
        .open_loop(&mut stepper, forces, setup.problem.substeps, false);
    let wall = clock.elapsed().as_secs_f64();
    fail.is_none().then_some(wall)
}
