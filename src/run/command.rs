//! What each command computes, from the resolved scene to the rows, the summary and the
//! warnings it prints (SPEC §4). No I/O: the binary writes what these return.
//!
//! Decisions where SPEC is silent (docs/decisions.md):
//! - `simulate` without `[drive]` and without `--forces` applies the rigid feed-forward of the
//!   scene's trajectory ([`setup::forward_drive`]), the paper's step 1 in open loop;
//! - the automatic substeps are evaluated at the rigid IK of the trajectory's start, else at
//!   q = 0 ([`setup::substep_pose`]), the same for every command, so that `simulate` replays
//!   an inverse output with the substeps it ran with;
//! - an inverse answer whose tip is farther from the path than [`SANE_TIP_ERROR`] of the reach
//!   is refused: its rows are still returned (and written), its summary says why in `stopped`.

use super::{InverseSolver, RunError, setup};
use crate::expr::Short;
use crate::integrate::Method;
use crate::inverse::{InverseOutcome, bisection, horizon, replay, stable};
use crate::model::Model;
use crate::output::rows::{ForceRecord, InverseRecord, RigidRecord, SimulateRecord};
use crate::output::summary::{HorizonSummary, InverseSummary, StableSummary};
use crate::rigid::rigid_trajectory;
use crate::scene::Scene;
use crate::simulate::{Grid, JointDrive, Outcome, Simulation, forces::ForceInput};
use std::path::Path;
use std::time::Instant;

/// The largest tip error of an accepted inverse answer, relative to the reach L1 + L2: 0.1
/// (SPEC §4). Farther from the path, the forces do not make the tip follow it in any sense a
/// user could rely on.
pub const SANE_TIP_ERROR: f64 = 0.1;

/// A long run's progress, reported as it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    /// `done` of `total` grid steps.
    Step {
        /// Steps done.
        done: usize,
        /// Steps in all.
        total: usize,
    },
    /// `done` of at most `total` iterations, at `cost` \[m²\].
    Iteration {
        /// Iterations done.
        done: usize,
        /// The most there can be.
        total: usize,
        /// The current cost \[m²\].
        cost: f64,
    },
}

/// `flexlink rigid`: the rigid inverse kinematics and dynamics on the solver grid.
pub fn rigid(scene: &Scene, model: &Model) -> Result<Vec<RigidRecord>, RunError> {
    let traj = setup::trajectory(scene, "`flexlink rigid`")?;
    let sv = setup::solver(scene, "`flexlink rigid`")?;
    let rows = rigid_trajectory(
        &model.rigid(),
        traj,
        scene.robot.joints.branch,
        sv.duration,
        sv.steps,
    )
    .map_err(|e| RunError::Ik {
        file: scene.source.clone(),
        source: e,
    })?;
    Ok(rows.iter().map(RigidRecord::from).collect())
}

/// `flexlink modes`: the natural frequencies ω \[rad/s\], ascending, of the elastic
/// coordinates with the joints locked at (q1, q2) — by default the trajectory's start (its
/// rigid IK, an error where that fails), else `[initial]`, else q = 0 (SPEC §4).
pub fn modes(
    scene: &Scene,
    model: &Model,
    q1: Option<f64>,
    q2: Option<f64>,
) -> Result<Vec<f64>, RunError> {
    for (name, v) in [("--q1", q1), ("--q2", q2)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(RunError::Request(format!(
                "{name}: {} is not a finite number",
                Short(v.unwrap_or_default())
            )));
        }
    }
    let start = match (&scene.trajectory, &scene.initial) {
        (Some(t), _) => {
            crate::rigid::path_state(&model.geometry, scene.robot.joints.branch, t, 0.0)
                .map_err(|e| RunError::Ik {
                    file: scene.source.clone(),
                    source: e,
                })?
                .q
        }
        (None, Some(i)) => i.q,
        (None, None) => [0.0; 2],
    };
    crate::modes::natural_frequencies(model, q1.unwrap_or(start[0]), q2.unwrap_or(start[1]))
        .map_err(|e| RunError::Request(format!("{}: {e}", scene.source)))
}

/// A forward run and what `simulate` reports of it.
#[derive(Clone, Debug)]
pub struct SimulateRun {
    /// The rows up to where it stopped, and why it stopped (`outcome.failure`).
    pub outcome: Outcome,
    /// Grid steps of the run, m.
    pub steps: usize,
    /// Substeps per grid step used; 0 where the steps were chosen by accuracy
    /// (`solver.rtol`, the default without `solver.substeps` or `--substeps`).
    pub substeps: usize,
}

/// `flexlink simulate`: forward dynamics on the solver grid under `forces` (a table, with the
/// name of where it came from for its errors), else the scene's `[drive]`, else the rigid
/// feed-forward of its trajectory; `substeps` overrides the scene's and the automatic choice.
/// A table must cover the run: its first time at 0 (a replay from before 0 is refused), its
/// last at or after T.
pub fn simulate(
    scene: &Scene,
    model: &Model,
    forces: Option<(ForceInput, &str)>,
    substeps: Option<usize>,
    progress: &mut dyn FnMut(Progress),
) -> Result<SimulateRun, RunError> {
    let sv = setup::solver(scene, "`flexlink simulate`")?;
    let mut windows = [0, 0];
    let drive = match forces {
        Some((table, source)) => {
            windows = check_coverage(&table, source, sv.duration, sv.steps)?;
            JointDrive::Forces(table)
        }
        None => setup::forward_drive(scene, model)?,
    };
    let (q0, qd0) = if windows[0] > 0 {
        // SPEC §4: a table from a negative first t starts there as the stable inverse does,
        // on the rigid motion along the path continued back, undeformed.
        let traj = setup::trajectory(scene, "a replay from a negative first t")?;
        let t0 = -(windows[0] as f64) * sv.dt();
        let st = crate::rigid::path_state(&model.geometry, scene.robot.joints.branch, traj, t0)
            .map_err(|e| RunError::Ik {
                file: scene.source.clone(),
                source: e,
            })?;
        (st.q, st.qd)
    } else {
        setup::forward_start(scene, model)?
    };
    let grid = Grid {
        duration: sv.duration,
        steps: sv.steps,
        substeps: substeps.unwrap_or_else(|| setup::substeps(scene, model, sv, sv.steps)),
        control: if substeps.is_some() {
            None
        } else {
            setup::control(sv)
        },
        before: windows[0],
        after: windows[1],
    };
    let mut stepper = Method::from_settings(&sv.integration).stepper();
    let total = grid.total();
    let outcome = Simulation::new(model, &drive).run(stepper.as_mut(), grid, q0, qd0, &mut |i| {
        progress(Progress::Step { done: i, total })
    });
    Ok(SimulateRun {
        substeps: if outcome.control.is_some() {
            0
        } else {
            grid.substeps
        },
        outcome,
        steps: total,
    })
}

impl SimulateRun {
    /// The rows as the CSV writes them.
    pub fn records(&self) -> Vec<SimulateRecord> {
        self.outcome.rows.iter().map(SimulateRecord::from).collect()
    }
}

/// The grid steps (before 0, after T) of a replay of `table`: a table's times must reach
/// from its first t to at least T \[s\] (to a relative 1e-9 of T, the slack with which
/// [`ForceInput::at`] reads grid times written as text). A first t < 0 must lie on the grid
/// Δt = T/m extended back (the stable inverse's rows, SPEC §4), and the run then starts there;
/// a table that goes on past T on that grid extends the run to its last whole step.
fn check_coverage(
    table: &ForceInput,
    file: &str,
    duration: f64,
    steps: usize,
) -> Result<[usize; 2], RunError> {
    let ForceInput::Table { t, .. } = table else {
        return Ok([0, 0]);
    };
    let slack = 1e-9 * duration.max(1.0);
    let dt = duration / steps as f64;
    let (first, last) = (t[0], t[t.len() - 1]);
    let mut windows = [0, 0];
    if first < -slack {
        let k = (-first / dt).round();
        if (k * dt + first).abs() > slack || k > 1e7 {
            return Err(RunError::Request(format!(
                "{file}: the forces start at t = {} s, which is not on the scene's grid of Δt = {} s extended before 0",
                Short(first),
                Short(dt)
            )));
        }
        windows[0] = k as usize;
    } else if first > slack {
        return Err(RunError::Request(format!(
            "{file}: the forces cover t = {} … {} s, the run needs t = 0 … {} s",
            Short(first),
            Short(last),
            Short(duration)
        )));
    }
    if last < duration - slack {
        return Err(RunError::Request(format!(
            "{file}: the forces cover t = {} … {} s, the run needs t = {} … {} s",
            Short(first),
            Short(last),
            Short(first.min(0.0)),
            Short(duration)
        )));
    }
    if last > duration + dt - slack {
        windows[1] = (((last - duration) / dt) * (1.0 + 1e-9)).floor().min(1e7) as usize;
    }
    Ok(windows)
}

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
    let reach = model.geometry.l1 + model.geometry.l2;
    let mut warnings = vec![];
    let start = Instant::now();
    let mut stable_part = None;
    let mut zeros = None;
    let mut post_actuation = 0.0;
    let mut steps_total = sv.steps;
    let (outcome, substeps, self_check, horizon_part, pre, pre_actuation) = match solver {
        InverseSolver::Bisection => {
            let settings = setup::bisection_settings(scene, model, sv.steps, sv.bisection.epsilon)?;
            let method = Method::from_settings(&sv.integration);
            let total = settings.steps;
            let o = bisection::solve(model, traj, settings, method, &mut |i| {
                progress(Progress::Step { done: i, total })
            });
            let d = replay::refined_difference(model, &o, traj, &settings, method)
                .map_err(|e| e.to_string());
            let check = self_check(
                d,
                reach,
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
            (o, k, check, None, vec![], 0.0)
        }
        InverseSolver::Horizon => {
            let settings = setup::horizon_settings(scene, model, sv.steps)?;
            warnings.extend(fixed_steps_warning(
                scene,
                model,
                sv.dt(),
                settings.substeps,
                "solver.horizon_substeps",
            ));
            let total = horizon::iteration_bound(&settings);
            let h = horizon::solve(model, traj, settings, &mut |k, cost| {
                progress(Progress::Iteration {
                    done: k,
                    total,
                    cost,
                })
            });
            let check = self_check(
                h.refined_difference.ok_or_else(String::new),
                reach,
                "the solver's run",
                "the forces rely on integration error; raise solver.horizon_substeps",
                &mut warnings,
            );
            let rows = &h.inverse.rows;
            let pre_max = |k: usize| h.pre.iter().map(|(_, f)| f[k].abs()).fold(0.0, f64::max);
            let part = HorizonSummary {
                stop: h.stop.name(),
                iterations: h.iterations,
                coarse_iterations: h.coarse_iterations,
                coarse_substeps: settings.substeps.div_ceil(horizon::COARSEN),
                runs: h.rollouts,
                cost: [
                    h.costs.first().copied().unwrap_or(f64::NAN),
                    h.costs.last().copied().unwrap_or(f64::NAN),
                ],
                max_tip_error_after_half_second: rows
                    .iter()
                    .filter(|r| r.t >= 0.5)
                    .map(|r| r.tip_error)
                    .fold(0.0, f64::max),
                max_w_tip: rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max),
                coarse_transfer: h.coarse_transfer.map(|(c, f)| [c, f]),
                pre_steps: h.pre.len(),
                pre_max_force: [pre_max(0), pre_max(1)],
            };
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
            (h.inverse, settings.substeps, check, Some(part), pre, t_pre)
        }
        InverseSolver::Stable => {
            let settings = setup::stable_settings(scene, model, sv.steps)?;
            warnings.extend(fixed_steps_warning(
                scene,
                model,
                sv.dt(),
                settings.substeps,
                "solver.stable_substeps",
            ));
            let total = stable::iteration_bound(&settings);
            let o = stable::solve(model, traj, settings, &mut |k, cost| {
                progress(Progress::Iteration {
                    done: k,
                    total,
                    cost,
                })
            })
            .map_err(|e| RunError::Request(format!("{}: {e}", scene.source)))?;
            let h = &o.horizon;
            let check = if h.inverse.rows.is_empty() {
                None
            } else {
                self_check(
                    h.refined_difference.ok_or_else(String::new),
                    reach,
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
            let rows = &h.inverse.rows;
            stable_part = Some(StableSummary {
                stop: h.stop.name(),
                iterations: h.iterations,
                runs: h.rollouts,
                cost: [
                    h.costs.first().copied().unwrap_or(f64::NAN),
                    h.costs.last().copied().unwrap_or(f64::NAN),
                ],
                replays: o.replays,
                windows: o.windows.sizing,
                windows_from_zeros: [o.windows.pre, o.windows.post],
                unstable_rates: o.windows.unstable_rates.map(|(a, b)| [a, b]),
                max_tip_error_windows: rows
                    .iter()
                    .filter(|r| !crate::inverse::on_path(r.t, sv.duration))
                    .map(|r| r.tip_error)
                    .fold(0.0, f64::max),
                max_w_tip: rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max),
            });
            zeros = Some(o.windows.zeros.iter().map(|z| [z.re, z.im]).collect());
            post_actuation = o.actuation[1];
            steps_total = sv.steps + ((o.actuation[0] + o.actuation[1]) / sv.dt()).round() as usize;
            (
                o.horizon.inverse,
                o.horizon.substeps,
                check,
                None,
                vec![],
                o.actuation[0],
            )
        }
    };
    let wall_s = start.elapsed().as_secs_f64();
    if let Some(last) = outcome.rows.last() {
        if let Some(w) =
            crate::simulate::spin_softening_warning(model, outcome.max_link2_rate, last.q)
        {
            warnings.push(w);
        }
    }
    let stopped = match &outcome.failure {
        Some(e) => Some(e.to_string()),
        None => insane_answer(&outcome, reach),
    };
    let fm = outcome.force_maxima();
    // The summary's tip errors are over the rows on [0, T].
    let (max_tip_error, rms_tip_error) = outcome.tip_errors_on_path(sv.duration);
    let unit = |k: usize| if model.is_revolute(k) { "N·m" } else { "N" };
    let summary = InverseSummary {
        solver: solver.name(),
        steps_written: outcome.rows.len().saturating_sub(1),
        steps_total,
        max_tip_error,
        rms_tip_error,
        failed_steps: outcome.failed_steps,
        forward_integrations: outcome.forward_integrations,
        wall_s,
        substeps,
        self_check,
        stopped,
        pre_actuation,
        post_actuation,
        zeros,
        max_delta: outcome.max_delta(),
        force_units: [unit(0), unit(1)],
        max_force: fm.held,
        max_force_rigid: fm.rigid,
        max_force_difference: fm.difference,
        max_link2_rate: [outcome.max_link2_rate.0, outcome.max_link2_rate.1],
        horizon: horizon_part,
        stable: stable_part,
    };
    Ok(InverseRun {
        outcome,
        pre,
        summary,
        warnings,
    })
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

/// Why an inverse answer is refused (SPEC §4): a tip farther from the path than
/// [`SANE_TIP_ERROR`] of the reach at some row, or a non-finite row.
fn insane_answer(o: &InverseOutcome, reach: f64) -> Option<String> {
    let worst = o
        .rows
        .iter()
        .max_by(|a, b| a.tip_error.total_cmp(&b.tip_error))?;
    let bound = SANE_TIP_ERROR * reach;
    (worst.tip_error.is_nan() || worst.tip_error > bound).then(|| {
        format!(
            "the answer is refused: the tip is {} m from the path at t = {} s, beyond {} % of the reach L1 + L2 = {} m; the forces do not make the tip follow the path",
            Short(worst.tip_error),
            Short(worst.t),
            100.0 * SANE_TIP_ERROR,
            Short(reach)
        )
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

/// `flexlink sweep`: the error-against-run-time rows of the scene's setting list, or of its
/// shard `K/N`; `progress(done, total, row)` after each row.
pub fn sweep(
    scene: &Scene,
    shard: Option<&str>,
    progress: &mut dyn FnMut(usize, usize, &crate::sweep::SweepRow),
) -> Result<Vec<crate::sweep::SweepRecord>, crate::sweep::SweepError> {
    let shard = shard.map_or(Ok((1, 1)), crate::sweep::parse_shard)?;
    let plan = crate::sweep::default_plan(scene)?;
    let rows = crate::sweep::sweep(scene, &plan, shard, progress)?;
    Ok(crate::sweep::records(&rows))
}

/// `flexlink merge`: the sweep shards' rows read from `inputs`, joined and sorted by setting
/// ([`crate::sweep::merge`]).
pub fn merge(inputs: &[&Path]) -> Result<Vec<crate::sweep::SweepRecord>, crate::sweep::SweepError> {
    let mut texts = vec![];
    for p in inputs {
        let file = p.display().to_string();
        let text = std::fs::read_to_string(p).map_err(|e| crate::sweep::SweepError::Merge {
            file: file.clone(),
            message: format!("cannot read: {e}"),
        })?;
        texts.push((file, text));
    }
    crate::sweep::merge(&texts)
}

/// `flexlink suite DIR`: every scene of `dir` run as fits it ([`crate::suite::run_case`]),
/// as the Markdown table.
pub fn suite(dir: &Path) -> Result<String, RunError> {
    let cases = crate::suite::cases(dir).map_err(|e| {
        RunError::Request(format!(
            "cannot read the suite directory {}: {e}",
            dir.display()
        ))
    })?;
    if cases.is_empty() {
        return Err(RunError::Request(format!(
            "{}: no scene files (*.toml)",
            dir.display()
        )));
    }
    let all: Vec<_> = cases
        .iter()
        .flat_map(|c| crate::suite::run_case(c))
        .collect();
    Ok(crate::suite::table(&all))
}
