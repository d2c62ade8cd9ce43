//! What each command computes, from the resolved scene to the rows, the summary and the
//! warnings it prints (SPEC §4). These functions write no files: the binary writes what they
//! return. Two read files: [`merge`] reads its shard CSVs, and [`suite`] reads its directory
//! and every scene file in it; the others take the scene and any forces table already read.
//!
//! Decisions where SPEC is silent (docs/decisions.md):
//! - `simulate` without `[drive]` and without `--forces` applies the rigid feed-forward of the
//!   scene's trajectory ([`setup::forward_drive`]), the paper's step 1 in open loop;
//! - the automatic substeps are evaluated at the rigid IK of the trajectory's start, else at
//!   q = 0 ([`setup::substep_pose`]), the same for every command, so that `simulate` replays
//!   an inverse output with the substeps it ran with;
//! - an inverse answer whose tip is farther from the path than [`SANE_TIP_ERROR`] of the reach
//!   is refused: its rows are still returned (and written), its summary says why in `stopped`.
//!
//! The inverse command, one function per solver, is `run/inverse.rs`; its [`inverse`],
//! [`InverseRun`] and [`SANE_TIP_ERROR`] are re-exported here, as is [`Progress`].

pub use super::inverse::{InverseRun, SANE_TIP_ERROR, inverse};
pub use super::progress::Progress;

use super::error::RunError;
use super::setup;
use crate::expr::Short;
use crate::integrate::Method;
use crate::model::Model;
use crate::output::rows::{RigidRecord, SimulateRecord};
use crate::rigid::rigid_trajectory;
use crate::scene::Scene;
use crate::simulate::{Grid, JointDrive, Outcome, Simulation, forces::ForceInput};
use std::path::Path;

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
        cause: e,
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
                    cause: e,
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
                cause: e,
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
    let dt = crate::time_grid::TimeGrid::new(duration, steps).dt();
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
    check_window_rows(t, file, duration, dt)?;
    Ok(windows)
}

/// Beyond \[0, T\] a forces table extends the run as an inverse's windows do: its rows follow
/// one another there, each held over the grid steps up to it. A row farther from its
/// neighbour there than the scene's duration T (and than Δt) — a stray row at t = 1e6, a first
/// row at −1e5 — is an error naming it (its 1-based row after the header; the one farther
/// from \[0, T\]), not a run stretched to it.
fn check_window_rows(t: &[f64], file: &str, duration: f64, dt: f64) -> Result<(), RunError> {
    let slack = 1e-6 * dt;
    let outside = |x: f64| x < -slack || x > duration + slack;
    let most = duration.max(dt) + slack;
    for (i, w) in t.windows(2).enumerate() {
        let gap = w[1] - w[0];
        if (outside(w[0]) || outside(w[1])) && gap > most {
            // the row farther from [0, T] is the stray one
            let (row, at) = if w[1] > duration {
                (i + 2, w[1])
            } else {
                (i + 1, w[0])
            };
            return Err(RunError::Request(format!(
                "{file}: row {row} (t = {} s) is {} s from its neighbour, more than the run's duration {} s: beyond [0, T] the forces extend the run row by row, as an inverse's windows do; a stray row?",
                Short(at),
                Short(gap),
                Short(duration)
            )));
        }
    }
    Ok(())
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
