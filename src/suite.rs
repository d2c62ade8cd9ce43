//! The stability suite (`flexlink suite [DIR]`): every scene of a directory run as fits it,
//! each run either completing with finite, reported errors or stopping with a one-line
//! diagnostic that names the cause and the time.
//!
//! A scene with a `[drive]` is simulated forward under it. A scene with a trajectory runs the
//! paper's inverse algorithm along it and, separately, a forward run under the open-loop
//! rigid forces of the same path ([`crate::run::forward_drive`]). The error reported is, for
//! an inverse run, max |χ(t_i) − χ^C(t_i)| \[m\] (the tip against the desired path); for a
//! forward run, the energy balance residual |E(T) − E(0) − W_joints + W_damping + W_hub| \[J\]
//! (SPEC §1: it vanishes as h → 0; a large value flags an unresolved run).

use crate::model::Model;
use crate::run::{self, InverseSolver, RunError};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseOutcome {
    /// It reached the end of the grid.
    Ok,
    /// A forward run reached the end of the grid with its energy balance off by more than
    /// [`crate::simulate::ENERGY_BALANCE_WARNING`] of its energy scale: finite, but the step
    /// does not resolve the motion (the warning, with the time).
    Unresolved {
        /// The warning.
        message: String,
    },
    /// It stopped: the short cause (as [`run::inverse_stop_kind`], or `scene`, `model`,
    /// `setup`) and the one-line diagnostic naming the time.
    Stopped {
        /// The short cause.
        kind: String,
        /// The diagnostic.
        message: String,
    },
}

/// One row of the suite's table.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    /// The scene's file stem.
    pub case: String,
    /// `inverse` or `simulate`.
    pub run: &'static str,
    /// How it ended.
    pub outcome: CaseOutcome,
    /// Grid rows written (t_0 included).
    pub rows: usize,
    /// The time of the last row \[s\].
    pub t_last: f64,
    /// The error (see the module documentation), finite.
    pub max_error: f64,
    /// What `max_error` measures, with its unit.
    pub error_of: &'static str,
    /// Wall time of the run \[s\].
    pub wall: f64,
    /// Whether every number the run produced is finite.
    pub finite: bool,
}

fn stopped(case: &str, run: &'static str, kind: &str, message: String) -> CaseResult {
    CaseResult {
        case: case.into(),
        run,
        outcome: CaseOutcome::Stopped {
            kind: kind.into(),
            message,
        },
        rows: 0,
        t_last: 0.0,
        max_error: 0.0,
        error_of: "",
        wall: 0.0,
        finite: true,
    }
}

fn setup_kind(e: &RunError) -> &'static str {
    match e {
        RunError::Ik { .. } => "ik",
        _ => "setup",
    }
}

/// Runs the scene at `path` as fits it (one or two [`CaseResult`]s); never panics on a bad
/// scene: that is a stopped row of kind `scene` or `model`.
pub fn run_case(path: &Path) -> Vec<CaseResult> {
    let case = path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into(),
    );
    let scene = match Scene::from_file(path) {
        Ok(s) => s,
        Err(e) => return vec![stopped(&case, "load", "scene", e.to_string())],
    };
    let model = match Model::from_robot(&scene.robot) {
        Ok(m) => m,
        Err(e) => {
            return vec![stopped(
                &case,
                "load",
                "model",
                format!("{}: {e}", scene.source),
            )];
        }
    };
    let mut out = vec![];
    if scene.trajectory.is_some() && scene.drive.is_none() {
        out.push(inverse_case(&case, &scene, &model));
    }
    out.push(forward_case(&case, &scene, &model));
    out
}

fn inverse_case(case: &str, scene: &Scene, model: &Model) -> CaseResult {
    let (steps, eps) = match run::solver(scene, "an inverse run") {
        Ok(sv) => (sv.steps, sv.bisection.epsilon),
        Err(e) => return stopped(case, "inverse", "setup", e.to_string()),
    };
    match run::inverse(scene, model, InverseSolver::Bisection, steps, eps) {
        Err(e) => stopped(case, "inverse", setup_kind(&e), e.to_string()),
        Ok((o, wall)) => {
            let finite = o.rows.iter().all(|r| {
                [r.t, r.q[0], r.q[1], r.f[0], r.f[1], r.tip[0], r.tip[1]]
                    .into_iter()
                    .chain([r.w_tip, r.slope_tip, r.delta, r.tip_error])
                    .all(f64::is_finite)
            });
            CaseResult {
                case: case.into(),
                run: "inverse",
                outcome: match &o.failure {
                    None => CaseOutcome::Ok,
                    Some(e) => CaseOutcome::Stopped {
                        kind: run::inverse_stop_kind(e).into(),
                        message: format!("{e}"),
                    },
                },
                rows: o.rows.len(),
                t_last: o.rows.last().map_or(0.0, |r| r.t),
                max_error: o.max_tip_error(),
                error_of: "tip vs path (m)",
                wall,
                finite,
            }
        }
    }
}

fn forward_case(case: &str, scene: &Scene, model: &Model) -> CaseResult {
    let setup = || -> Result<_, RunError> {
        let sv = run::solver(scene, "a forward run")?;
        let method = crate::integrate::Method::from_settings(&sv.integration);
        let drive = run::forward_drive(scene, model)?;
        let k = run::substeps(scene, model, sv, sv.steps);
        run::forward(scene, model, &drive, method, sv.steps, k)
    };
    match setup() {
        Err(e) => stopped(case, "simulate", setup_kind(&e), e.to_string()),
        Ok((o, wall)) => {
            let finite = o.rows.iter().all(|r| {
                [r.t, r.q[0], r.q[1], r.qd[0], r.qd[1], r.f[0], r.f[1]]
                    .into_iter()
                    .chain([r.tip[0], r.tip[1], r.w_tip, r.slope_tip, r.energy])
                    .all(f64::is_finite)
            });
            let balance = match (o.rows.first(), o.rows.last()) {
                (Some(a), Some(b)) => {
                    (b.energy - a.energy - o.work + o.dissipation + o.hub_work).abs()
                }
                _ => 0.0,
            };
            CaseResult {
                case: case.into(),
                run: "simulate",
                outcome: match &o.failure {
                    None => match crate::simulate::energy_balance_warning(&o) {
                        Some(message) => CaseOutcome::Unresolved { message },
                        None => CaseOutcome::Ok,
                    },
                    Some(e) => CaseOutcome::Stopped {
                        kind: run::forward_stop_kind(e).into(),
                        message: format!("{e}"),
                    },
                },
                rows: o.rows.len(),
                t_last: o.rows.last().map_or(0.0, |r| r.t),
                max_error: if balance.is_finite() { balance } else { 0.0 },
                error_of: "energy balance (J)",
                wall,
                finite: finite && balance.is_finite(),
            }
        }
    }
}

/// The scene files (`*.toml`) of `dir`, sorted by name.
pub fn cases(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

/// `text` as one Markdown table cell: `|` escaped (`\\|`, shown as `|`), line ends as spaces,
/// so that no name or message splits a row.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// The suite's table as Markdown: case, run, outcome, max error, wall time.
pub fn table(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "| case | run | outcome | max error | error of | wall (s) |\n|---|---|---|---|---|---|\n",
    );
    for r in results {
        let outcome = match &r.outcome {
            CaseOutcome::Ok => format!("ok (t = {} s)", r.t_last),
            CaseOutcome::Unresolved { message } => format!("unresolved: {message}"),
            CaseOutcome::Stopped { kind, message } => format!("stopped ({kind}): {message}"),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.3e} | {} | {:.3} |\n",
            cell(&r.case),
            cell(r.run),
            cell(&outcome),
            r.max_error,
            cell(r.error_of),
            r.wall
        ));
    }
    s
}
