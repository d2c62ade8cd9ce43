//! `flexlink inverse`: the joint forces that make the tip follow the trajectory. One function
//! per solver ([`solve_bisection`], [`solve_horizon`], [`solve_stable`]) runs it with its
//! self-check and returns a [`SolverRun`] — the outcome, the substeps, the self-check, the
//! windows and the solver's own figures, as named fields — from which [`inverse`] assembles
//! the summary once ([`SolverRun::finish`]).
//!
//! Decision where SPEC is silent (docs/decisions.md): an inverse answer whose tip is farther
//! from the path than [`SANE_TIP_ERROR`] of the reach is refused: its rows are still returned
//! (and written), its summary says why in `stopped`.

use super::choice::InverseSolver;
use super::error::RunError;
use super::progress::Progress;
use super::setup;
use crate::expr::Short;
use crate::integrate::Method;
use crate::inverse::{InverseOutcome, bisection, horizon, replay, stable};
use crate::model::Model;
use crate::output::rows::{ForceRecord, InverseRecord};
use crate::output::summary::{HorizonSummary, InverseSummary, StableSummary};
use crate::scene::{Scene, Solver};
use crate::trajectory::Trajectory;
use std::time::Instant;

/// The largest tip error of an accepted inverse answer, relative to the reach L1 + L2: 0.1
/// (SPEC §4). Farther from the path, the forces do not make the tip follow it in any sense a
/// user could rely on.
pub const SANE_TIP_ERROR: f64 = 0.1;

/// An inverse run and what `inverse` reports of it.
#[derive(Clone, Debug)]
pub struct InverseRun {
    /// The rows up to where it stopped, and why (`outcome.failure`).
    pub outcome: InverseOutcome,
    /// The horizon solver's pre-actuation forces (t ≤ 0), for `--pre`; empty otherwise.
    pub pre: Vec<ForceRecord>,
    /// The summary (SPEC §4); `summary.stopped` is set when the run stopped or its answer is
    /// refused, and then the command exits non-zero.
    pub summary: InverseSummary,
    /// One-line warnings: the self-check, the model's validity.
    pub warnings: Vec<String>,
}

impl InverseRun {
    /// The rows as the CSV writes them.
    pub fn records(&self) -> Vec<InverseRecord> {
        self.outcome.rows.iter().map(InverseRecord::from).collect()
    }
}

/// What one solver's run gives the command: its rows, the figures of the summary that differ
/// by solver, and its warnings so far (in the order they are printed).
struct SolverRun {
    /// The rows up to where it stopped, and why (`outcome.failure`).
    outcome: InverseOutcome,
    /// The fixed substeps per grid step the forces were computed with; 0 where the steps were
    /// chosen by accuracy.
    substeps: usize,
    /// The refined replay's tip difference \[m\]; `None` where that replay failed (or, for the
    /// stable inverse, there are no rows).
    self_check: Option<f64>,
    /// The refined replay's largest tip error on \[0, T\] \[m\]: what the answer is judged by
    /// ([`insane_answer`]); `None` where that replay failed.
    refined_tip_error: Option<f64>,
    /// Grid steps of the run, m, with the stable inverse's windows.
    steps_total: usize,
    /// T_pre and T_post \[s\] (0 without).
    actuation: [f64; 2],
    /// The stable inverse's zeros at the path's start, \[re, im\] \[1/s\].
    zeros: Option<Vec<[f64; 2]>>,
    /// The horizon solver's pre-actuation forces (t ≤ 0); empty otherwise.
    pre: Vec<ForceRecord>,
    /// The whole-horizon solver's own figures.
    horizon: Option<HorizonSummary>,
    /// The stable inverse's own figures.
    stable: Option<StableSummary>,
    /// One-line warnings: the fixed steps, the self-check, the windows, the step control.
    warnings: Vec<String>,
}

impl SolverRun {
    /// A run of `steps` grid steps without windows, pre-actuation or figures of its own.
    fn plain(
        outcome: InverseOutcome,
        substeps: usize,
        self_check: Option<f64>,
        steps: usize,
        warnings: Vec<String>,
    ) -> SolverRun {
        SolverRun {
            outcome,
            substeps,
            self_check,
            refined_tip_error: None,
            steps_total: steps,
            actuation: [0.0; 2],
            zeros: None,
            pre: vec![],
            horizon: None,
            stable: None,
            warnings,
        }
    }
}

/// `flexlink inverse --solver SOLVER`: the joint forces that make the tip follow the
/// trajectory, with the self-check (the forces replayed at twice the substeps) and the
/// validity warning of the linear beam.
pub fn inverse(
    scene: &Scene,
    model: &Model,
    solver: InverseSolver,
    progress: &mut dyn FnMut(Progress),
) -> Result<InverseRun, RunError> {
    let traj = setup::trajectory(scene, "`flexlink inverse`")?;
    let sv = setup::solver(scene, "`flexlink inverse`")?;
    let start = Instant::now();
    let run = match solver {
        InverseSolver::Bisection => solve_bisection(scene, model, traj, sv, progress)?,
        InverseSolver::Horizon => solve_horizon(scene, model, traj, sv, progress)?,
        InverseSolver::Stable => solve_stable(scene, model, traj, sv, progress)?,
    };
    let wall_s = start.elapsed().as_secs_f64();
    Ok(run.finish(model, solver, sv.duration, wall_s))
}

/// The reach L1 + L2 \[m\].
fn reach(model: &Model) -> f64 {
    model.geometry.l1 + model.geometry.l2
}

/// The paper's algorithm ([`bisection::solve`]) on the scene's grid, its self-check by
/// [`replay::refined_difference`].
fn solve_bisection(
    scene: &Scene,
    model: &Model,
    traj: &Trajectory,
    sv: &Solver,
    progress: &mut dyn FnMut(Progress),
) -> Result<SolverRun, RunError> {
    let settings = setup::bisection_settings(scene, model, sv.steps, sv.bisection.epsilon)?;
    let method = Method::from_settings(&sv.integration);
    let total = settings.steps;
    let o = bisection::solve(model, traj, settings, method, &mut |i| {
        progress(Progress::Step { done: i, total })
    });
    let refined = replay::refined_difference(model, &o, traj, &settings, method);
    let mut warnings = vec![];
    let check = self_check(
        refined
            .as_ref()
            .map(|r| r.difference)
            .map_err(|e| e.to_string()),
        reach(model),
        "the run",
        if settings.control.is_some() {
            "the rows are not what the forces do to that accuracy; lower solver.rtol"
        } else {
            "the rows are not what the forces do to that accuracy; raise solver.substeps"
        },
        &mut warnings,
    );
    warnings.extend(o.warnings.iter().cloned());
    let k = if settings.control.is_some() {
        0
    } else {
        settings.substeps
    };
    let mut run = SolverRun::plain(o, k, check, sv.steps, warnings);
    run.refined_tip_error = refined.ok().map(|r| r.tip_error);
    Ok(run)
}

/// The whole-horizon least squares ([`horizon::solve`]) from the fixed start, with its
/// pre-actuation forces.
fn solve_horizon(
    scene: &Scene,
    model: &Model,
    traj: &Trajectory,
    sv: &Solver,
    progress: &mut dyn FnMut(Progress),
) -> Result<SolverRun, RunError> {
    let settings = setup::horizon_settings(scene, model, sv.steps)?;
    let mut warnings: Vec<String> = fixed_steps_warning(
        scene,
        model,
        sv.dt(),
        settings.substeps,
        "solver.horizon_substeps",
    )
    .into_iter()
    .collect();
    let mut counted = iterations(horizon::iteration_bound(&settings), progress);
    let h = horizon::solve(model, traj, settings, &mut counted);
    let check = self_check(
        h.refined_difference.ok_or_else(String::new),
        reach(model),
        "the solver's run",
        "the forces rely on integration error; raise solver.horizon_substeps",
        &mut warnings,
    );
    let part = horizon_summary(&h, settings.substeps);
    let pre: Vec<ForceRecord> = h
        .pre
        .iter()
        .map(|&(t, f)| ForceRecord {
            t,
            f1: f[0],
            f2: f[1],
        })
        .collect();
    let t_pre = h.pre.len() as f64 * sv.dt();
    let mut run = SolverRun::plain(h.inverse, settings.substeps, check, sv.steps, warnings);
    run.refined_tip_error = h.refined_tip_error;
    run.actuation[0] = t_pre;
    run.pre = pre;
    run.horizon = Some(part);
    Ok(run)
}

/// The whole-horizon solver's own figures of the summary, its fixed steps being `substeps`.
fn horizon_summary(h: &horizon::HorizonOutcome, substeps: usize) -> HorizonSummary {
    let rows = &h.inverse.rows;
    let pre_max = |k: usize| h.pre.iter().map(|(_, f)| f[k].abs()).fold(0.0, f64::max);
    HorizonSummary {
        stop: h.stop.name(),
        iterations: h.iterations,
        coarse_iterations: h.coarse_iterations,
        coarse_substeps: substeps.div_ceil(horizon::COARSEN),
        runs: h.rollouts,
        cost: first_and_last(&h.costs),
        max_tip_error_after_half_second: rows
            .iter()
            .filter(|r| r.t >= 0.5)
            .map(|r| r.tip_error)
            .fold(0.0, f64::max),
        max_w_tip: rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max),
        coarse_transfer: h.coarse_transfer.map(|(c, f)| [c, f]),
        pre_steps: h.pre.len(),
        pre_max_force: [pre_max(0), pre_max(1)],
    }
}

/// The first and the last of `costs` \[m²\], NaN where there are none.
fn first_and_last(costs: &[f64]) -> [f64; 2] {
    [
        costs.first().copied().unwrap_or(f64::NAN),
        costs.last().copied().unwrap_or(f64::NAN),
    ]
}

/// The stable inverse ([`stable::solve`]) with its pre- and post-actuation windows on the
/// grid extended before 0 and after T.
fn solve_stable(
    scene: &Scene,
    model: &Model,
    traj: &Trajectory,
    sv: &Solver,
    progress: &mut dyn FnMut(Progress),
) -> Result<SolverRun, RunError> {
    let settings = setup::stable_settings(scene, model, sv.steps)?;
    let mut warnings: Vec<String> = fixed_steps_warning(
        scene,
        model,
        sv.dt(),
        settings.substeps,
        "solver.stable_substeps",
    )
    .into_iter()
    .collect();
    let mut counted = iterations(stable::iteration_bound(&settings), progress);
    let o = stable::solve(model, traj, settings, &mut counted)
        .map_err(|e| RunError::Request(format!("{}: {e}", scene.source)))?;
    let h = &o.horizon;
    let check = if h.inverse.rows.is_empty() {
        None
    } else {
        self_check(
            h.refined_difference.ok_or_else(String::new),
            reach(model),
            "the solver's run",
            "the forces rely on integration error; raise solver.stable_substeps",
            &mut warnings,
        )
    };
    for (k, name) in ["before 0", "after T"].iter().enumerate() {
        if o.windows.sizing[k] == stable::Sizing::Truncated {
            warnings.push(format!(
                "the window {name} is cut to {} s, where the path continued leaves the workspace (the zeros ask for more)",
                Short(o.actuation[k])
            ));
        }
    }
    let capture = capture_warning(model, &o);
    if capture.is_none() {
        warnings.extend(unconverged_warning(model, &o, sv.duration));
    }
    warnings.extend(capture);
    let part = stable_summary(&o, sv.duration);
    let zeros = Some(o.windows.zeros.iter().map(|z| [z.re, z.im]).collect());
    let steps_total = sv.steps + ((o.actuation[0] + o.actuation[1]) / sv.dt()).round() as usize;
    let mut run = SolverRun::plain(
        o.horizon.inverse,
        o.horizon.substeps,
        check,
        steps_total,
        warnings,
    );
    run.refined_tip_error = o.horizon.refined_tip_error;
    run.actuation = o.actuation;
    run.zeros = zeros;
    run.stable = Some(part);
    Ok(run)
}

/// A stable solve that did not converge (and is not the node clamp's, which
/// [`capture_warning`] explains): its stop, how far the tip is from the path on \[0, T\]
/// against the tolerance, the likely cause and what to try. A zero whose |Re σ| changes it by
/// less than e³ over T_pre leaves the arm's internal motion weakly pinned by the windows (an
/// undamped or lightly damped arm).
fn unconverged_warning(model: &Model, o: &stable::StableOutcome, duration: f64) -> Option<String> {
    let h = &o.horizon;
    if h.stop == horizon::Stop::Converged || h.inverse.rows.is_empty() {
        return None;
    }
    let (max, _) = h.inverse.tip_errors_on_path(duration);
    let tolerance = stable::TRACKING_TOLERANCE * reach(model);
    let slowest = o
        .windows
        .zeros
        .iter()
        .map(|z| z.re.abs())
        .fold(f64::INFINITY, f64::min);
    let cause = if slowest * o.actuation[0] < 3.0 {
        format!(
            "a zero of the tip output lies at |Re| = {} 1/s, near the imaginary axis: over the window before 0 it grows or decays by a factor {} only, so the windows pin the arm's internal motion weakly (an undamped or lightly damped arm); ",
            Short(slowest),
            Short((slowest * o.actuation[0]).exp())
        )
    } else {
        String::new()
    };
    Some(format!(
        "the stable inverse stopped {} with the tip {} m from the path on [0, T] (its tolerance {} m), so the answer is its best least squares; {cause}try damping ([damping] alpha, beta), longer windows (solver.pre_actuation, solver.post_actuation) or more iterations (solver.stable_max_iterations)",
        h.stop.name(),
        Short(max),
        Short(tolerance)
    ))
}

/// With the paper's node clamp on a P joint 2 and a stable solve that did not converge: the
/// warning naming the hub events as what keeps it from exact tracking — the grid times at which
/// the count of clamped nodes changes along the flexible d2 of its rows (a release frees a node
/// at rest, a capture zeroes its motion at once: a jump in the boundary condition that held
/// forces cannot follow exactly).
fn capture_warning(model: &Model, o: &stable::StableOutcome) -> Option<String> {
    let h = &o.horizon;
    let n = model.elements;
    if model.is_revolute(1) || n == 0 || model.hub_aligned() || h.stop == horizon::Stop::Converged {
        return None;
    }
    let clamped = |q2: f64| model.clamp(q2).clamped_nodes(n);
    let (mut releases, mut captures) = (vec![], vec![]);
    for w in h.inverse.rows.windows(2) {
        let (before, after) = (clamped(w[0].q[1]), clamped(w[1].q[1]));
        if after < before {
            releases.push(w[1].t);
        } else if after > before {
            captures.push(w[1].t);
        }
    }
    if releases.is_empty() && captures.is_empty() {
        return None;
    }
    Some(format!(
        "link2.hub = \"nodes\": the node clamp releases nodes at t = {} s and captures them at t = {} s (grid rows), jumps in the boundary condition that held forces cannot follow exactly, so the stable inverse returns its best least-squares answer ({}); link2.hub = \"aligned\" (the default) has none",
        times_list(&releases),
        times_list(&captures),
        h.stop.name()
    ))
}

/// Up to six times \[s\], comma-separated, then the count; "none" for no time.
fn times_list(times: &[f64]) -> String {
    const SHOWN: usize = 6;
    if times.is_empty() {
        return "none".to_string();
    }
    let mut shown: Vec<String> = times
        .iter()
        .take(SHOWN)
        .map(|&t| Short(t).to_string())
        .collect();
    if times.len() > SHOWN {
        shown.push(format!("… ({} in all)", times.len()));
    }
    shown.join(", ")
}

/// The stable inverse's own figures of the summary, on a path of `duration` T \[s\].
fn stable_summary(o: &stable::StableOutcome, duration: f64) -> StableSummary {
    let h = &o.horizon;
    let rows = &h.inverse.rows;
    StableSummary {
        method: o.method.name(),
        stop: h.stop.name(),
        iterations: h.iterations,
        runs: h.rollouts,
        cost: first_and_last(&h.costs),
        replays: o.replays,
        windows: o.windows.sizing,
        windows_from_zeros: [o.windows.pre, o.windows.post],
        unstable_rates: o.windows.unstable_rates.map(|(a, b)| [a, b]),
        max_tip_error_windows: rows
            .iter()
            .filter(|r| !crate::inverse::on_path(r.t, duration))
            .map(|r| r.tip_error)
            .fold(0.0, f64::max),
        max_w_tip: rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max),
    }
}

impl SolverRun {
    /// The command's run: the validity warning of the linear beam appended to the solver's
    /// warnings, the summary assembled ([`SolverRun::summary`]).
    fn finish(
        self,
        model: &Model,
        solver: InverseSolver,
        duration: f64,
        wall_s: f64,
    ) -> InverseRun {
        let summary = self.summary(model, solver, duration, wall_s);
        let mut warnings = self.warnings;
        if let Some(last) = self.outcome.rows.last() {
            let rate = self.outcome.max_link2_rate;
            warnings.extend(crate::simulate::spin_softening_warning(model, rate, last.q));
        }
        InverseRun {
            outcome: self.outcome,
            pre: self.pre,
            summary,
            warnings,
        }
    }

    /// The summary (SPEC §4): the tip errors over the rows on \[0, `duration`\], `stopped`
    /// set where the run stopped or its answer is refused ([`insane_answer`]).
    fn summary(
        &self,
        model: &Model,
        solver: InverseSolver,
        duration: f64,
        wall_s: f64,
    ) -> InverseSummary {
        let outcome = &self.outcome;
        let stopped = match &outcome.failure {
            Some(e) => Some(e.to_string()),
            None => insane_answer(outcome, reach(model), duration, self.refined_tip_error),
        };
        let fm = outcome.force_maxima();
        // The summary's tip errors are over the rows on [0, T].
        let (max_tip_error, rms_tip_error) = outcome.tip_errors_on_path(duration);
        let unit = |k: usize| if model.is_revolute(k) { "N·m" } else { "N" };
        InverseSummary {
            solver: solver.name(),
            steps_written: outcome.rows.len().saturating_sub(1),
            steps_total: self.steps_total,
            max_tip_error,
            rms_tip_error,
            failed_steps: outcome.failed_steps,
            forward_integrations: outcome.forward_integrations,
            wall_s,
            substeps: self.substeps,
            self_check: self.self_check,
            max_tip_error_refined: self.refined_tip_error,
            stopped,
            pre_actuation: self.actuation[0],
            post_actuation: self.actuation[1],
            zeros: self.zeros.clone(),
            max_delta: outcome.max_delta(),
            force_units: [unit(0), unit(1)],
            max_force: fm.held,
            max_force_rigid: fm.rigid,
            max_force_difference: fm.difference,
            max_link2_rate: [outcome.max_link2_rate.0, outcome.max_link2_rate.1],
            horizon: self.horizon.clone(),
            stable: self.stable.clone(),
        }
    }
}

/// The solvers' progress `(k, cost)` as [`Progress::Iteration`] of at most `total`.
fn iterations(total: usize, progress: &mut dyn FnMut(Progress)) -> impl FnMut(usize, f64) + '_ {
    move |done, cost| progress(Progress::Iteration { done, total, cost })
}

/// The warning of an inverse solver whose fixed steps, `substeps` per grid step of `dt` \[s\],
/// leave the highest free mode (ω_max at [`setup::substep_pose`]) unresolved: h·ω_max above
/// [`crate::integrate::MAX_H_OMEGA`] (the automatic rule's cap of 8 substeps, or a scene's
/// `key`). Its content is then damped by ρ∞, not resolved.
fn fixed_steps_warning(
    scene: &Scene,
    model: &Model,
    dt: f64,
    substeps: usize,
    key: &str,
) -> Option<String> {
    use crate::integrate::{MAX_H_OMEGA, highest_frequency};
    if model.elements == 0 {
        return None;
    }
    let w = highest_frequency(model, setup::substep_pose(scene, model));
    let h = dt / substeps.max(1) as f64;
    (h * w > MAX_H_OMEGA).then(|| {
        format!(
            "the solver's fixed steps of {h:.3e} s ({substeps} per grid step) resolve modes below {:.4e} rad/s, and the highest free mode is {w:.4e} rad/s: its content is damped numerically (rho_inf), not resolved; raise {key} to resolve it",
            MAX_H_OMEGA / h
        )
    })
}

/// Why an inverse answer is refused (SPEC §4, "judged by its own refined replay, on [0, T]"):
/// a tip farther from the path than [`SANE_TIP_ERROR`] of the reach at a row on
/// \[0, `duration`\] (the stable inverse's windows leave the tip free) or in the refined
/// replay of the forces there (`refined`, \[m\]), or a non-finite row.
fn insane_answer(
    o: &InverseOutcome,
    reach: f64,
    duration: f64,
    refined: Option<f64>,
) -> Option<String> {
    let bound = SANE_TIP_ERROR * reach;
    let beyond = |e: f64| e.is_nan() || e > bound;
    let refuse = |what: String| {
        format!(
            "the answer is refused: {what}, beyond {} % of the reach L1 + L2 = {} m; the forces do not make the tip follow the path",
            100.0 * SANE_TIP_ERROR,
            Short(reach)
        )
    };
    if let Some(r) = o.rows.iter().find(|r| r.tip_error.is_nan()) {
        return Some(refuse(format!(
            "the tip error is not finite at t = {} s",
            Short(r.t)
        )));
    }
    let worst = o
        .rows
        .iter()
        .filter(|r| crate::inverse::on_path(r.t, duration))
        .max_by(|a, b| a.tip_error.total_cmp(&b.tip_error));
    if let Some(w) = worst.filter(|w| beyond(w.tip_error)) {
        return Some(refuse(format!(
            "the tip is {} m from the path at t = {} s",
            Short(w.tip_error),
            Short(w.t)
        )));
    }
    refined.filter(|&e| beyond(e)).map(|e| {
        refuse(format!(
            "replayed with twice the substeps, the tip is {} m from the path on [0, T]",
            Short(e)
        ))
    })
}

/// The self-check's value \[m\] (`None` where the replay failed), with a warning pushed when
/// the refined replay differs from `what` by more than `replay::SELF_CHECK_WARNING` of
/// `reach` (naming the `consequence`), or failed.
fn self_check(
    d: Result<f64, String>,
    reach: f64,
    what: &str,
    consequence: &str,
    warnings: &mut Vec<String>,
) -> Option<f64> {
    use replay::{REFINE, SELF_CHECK_WARNING};
    let scale = reach.max(1.0);
    match d {
        Ok(d) => {
            if d > SELF_CHECK_WARNING * scale {
                warnings.push(format!(
                    "the refined replay (substeps x{REFINE}) differs from {what} by {} m at the tip: {consequence}",
                    Short(d)
                ));
            }
            Some(d)
        }
        Err(e) => {
            let why = if e.is_empty() {
                String::new()
            } else {
                format!(": {e}")
            };
            warnings.push(format!(
                "the refined replay (substeps x{REFINE}) failed{why}"
            ));
            None
        }
    }
}
