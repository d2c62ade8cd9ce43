//! Error against run time (`flexlink sweep`, SPEC §4): one row per solver setting.
//!
//! # What is swept
//! [`default_plan`] builds the setting list from the scene's own m₀ = `solver.steps`,
//! n₀ = `link2.elements` and ε₀ = `solver.epsilon`, method by method ([`SweepMethod::all`];
//! a further inverse solver is one more [`InverseSolver`] and appears here by itself):
//! - the paper's inverse algorithm: m ∈ {m₀/4, m₀/2, m₀, 2m₀} at ε₀, n₀ (`vary = steps`);
//!   ε ∈ {1000ε₀, 100ε₀, 10ε₀} at m₀, n₀ (`vary = epsilon`); n ∈ {n₀ − 2, n₀ + 3} at m₀, ε₀
//!   (`vary = elements`). Substeps as the solver runs them (scene, else the automatic rule).
//! - the whole-horizon inverse (a least-squares solve of all the forces by Levenberg–Marquardt
//!   over Riccati steps, seconds to a minute per run): only the cheap m ∈ {min(m₀, 50), min(m₀, 100)} at n₀ (`vary = steps`),
//!   the iteration cap at most [`HORIZON_MAX_ITERATIONS`] per phase; ε does not apply (empty).
//! - generalized-α (forward): m ∈ {m₀/2, m₀, 2m₀, 4m₀, 8m₀} with one integrator step per grid
//!   step (h = T/m, so cost and error follow m), and n ∈ {n₀ − 2, n₀ + 3} at 2m₀.
//! - Dormand–Prince 5(4) (forward, adaptive): its accuracy is set by its tolerance, not by
//!   the grid, so rtol ∈ {1e-3, 1e-5, 1e-7, 1e-9} (atol = rtol/100) at m₀ (`vary = rtol`),
//!   and n ∈ {n₀ − 2, n₀ + 3} at rtol 1e-7.
//!
//! Forward runs are driven by the scene's `[drive]`, or else open loop by the rigid inverse
//! dynamics of its trajectory ([`crate::run::forward_drive`]), the same continuous force on
//! every grid.
//!
//! # Errors
//! `max_tip_error`, `rms_tip_error` \[m\]: |χ_run(t_i) − χ_ref(t_i)| over the run's grid
//! against a converged reference of the same kind at the same n (so they measure the time
//! discretization and solver tolerance; the rows that vary n show the cost of n): for the
//! paper's inverse algorithm the same solver at 4m₀ and ε₀/10, for the horizon solver the same
//! solver at min(m₀, 200) with the same cap, for the forward methods Dormand–Prince at
//! rtol 1e-11, atol 1e-13 on the 8m₀ grid. The reference is sampled at t_i by linear
//! interpolation (exact on these nested grids). Where the run or the reference stopped early,
//! the error is taken over the common interval only: `t_stop` says where the run got and
//! `ref_t_stop` where the reference got (on C_PR the paper's algorithm diverges at every
//! setting, its reference at 0.0125 s, so for the inverse the path error below is the
//! meaningful one: the exact inverse solution's tip lies on the path).
//!
//! `path_max_error`, `path_rms_error` \[m\]: for an inverse row, the inverse's joint forces
//! (held over each step, as `inverse` writes them) replayed by generalized-α with four times
//! the run's substeps, its tip against the desired path χ(t_i); for a forward row, its tip
//! against the path (how far the open-loop rigid forces miss it). Empty without a trajectory.
//!
//! Columns that do not apply are empty: `epsilon` and `max_delta` for forward rows, `rtol`
//! for generalized-α and the inverse solvers. `failed_steps` is 0 for forward rows;
//! `forward_steps` counts forward integrations (inverse) or integrator steps (forward).
//! `stop` is empty for a run that reached T, else a short cause ([`crate::run`]); nothing is
//! ever NaN: metrics are taken over finite samples only.
//!
//! # Shards
//! `--shard K/N` runs the settings with index i ≡ K − 1 (mod N) of the list (deterministic),
//! each shard computing the references its rows need; [`merge`] joins shard CSVs, sorting by
//! the `setting` column, so a merged sweep equals the unsharded one but for `wall_s`.

pub mod plot;

use crate::integrate::{Method, explicit::Pair};
use crate::model::{Model, ModelError};
use crate::run::{self, InverseSolver, RunError};
use crate::scene::Scene;
use crate::simulate::{Grid, JointDrive, Simulation, forces::ForceInput};
use std::collections::HashMap;

/// The columns of a sweep CSV: SPEC §4's ten, then this toolkit's.
pub const COLUMNS: &[&str] = &[
    "method",
    "steps",
    "epsilon",
    "elements",
    "wall_s",
    "max_tip_error",
    "rms_tip_error",
    "max_delta",
    "forward_steps",
    "failed_steps",
    "rtol",
    "substeps",
    "t_stop",
    "stop",
    "path_max_error",
    "path_rms_error",
    "vary",
    "ref_t_stop",
    "setting",
];

/// The iteration cap (per phase) of the horizon solver's sweep rows and reference: 5 — a few
/// iterations already take the tip error from the open loop's to a fraction of it, and a
/// sweep must stay affordable.
pub const HORIZON_MAX_ITERATIONS: usize = 5;

/// The scene as the horizon solver's sweep rows run it: its iteration cap lowered to
/// [`HORIZON_MAX_ITERATIONS`] at most.
fn horizon_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    if let Some(sv) = s.solver.as_mut() {
        sv.horizon.max_iterations = sv.horizon.max_iterations.min(HORIZON_MAX_ITERATIONS);
    }
    s
}

/// Reference tolerances of Dormand–Prince for the forward reference run: rtol 1e-11,
/// atol 1e-13 (m, rad).
pub const REFERENCE_RTOL: f64 = 1e-11;

/// Errors of a sweep, each naming the file.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SweepError {
    /// A run could not be set up.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The model could not be built.
    #[error("{file}: {cause}")]
    Model {
        /// The scene file.
        file: String,
        /// The cause.
        cause: ModelError,
    },
    /// `--shard` is not K/N with 1 ≤ K ≤ N.
    #[error("--shard `{text}`: expected K/N with 1 <= K <= N")]
    Shard {
        /// What was given.
        text: String,
    },
    /// A CSV to merge cannot be read or does not fit.
    #[error("{file}: {message}")]
    Merge {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
}

/// What a sweep row runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SweepMethod {
    /// An inverse solver along the scene's trajectory.
    Inverse(InverseSolver),
    /// Forward, implicit generalized-α.
    GeneralizedAlpha,
    /// Forward, explicit adaptive Dormand–Prince 5(4).
    Dopri5,
}

impl SweepMethod {
    /// Every method, inverse solvers first.
    pub fn all() -> Vec<SweepMethod> {
        let mut v: Vec<SweepMethod> = InverseSolver::ALL
            .iter()
            .map(|&s| SweepMethod::Inverse(s))
            .collect();
        v.extend([SweepMethod::GeneralizedAlpha, SweepMethod::Dopri5]);
        v
    }

    /// The name in the `method` column.
    pub fn name(self) -> &'static str {
        match self {
            SweepMethod::Inverse(s) => s.name(),
            SweepMethod::GeneralizedAlpha => "generalized-alpha",
            SweepMethod::Dopri5 => "dopri5",
        }
    }
}

/// One setting of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// The method.
    pub method: SweepMethod,
    /// Grid steps m.
    pub steps: usize,
    /// ε \[m\] (inverse solvers only).
    pub epsilon: Option<f64>,
    /// Elements n.
    pub elements: usize,
    /// Relative tolerance (Dormand–Prince only); atol = rtol/100.
    pub rtol: Option<f64>,
    /// Which parameter this row varies from the base setting: `steps`, `epsilon`,
    /// `elements` or `rtol`.
    pub vary: &'static str,
}

/// The setting list of a sweep of `scene` (see the module documentation).
pub fn default_plan(scene: &Scene) -> Result<Vec<Setting>, SweepError> {
    let sv = run::solver(scene, "a sweep")?;
    let (m0, n0, e0) = (sv.steps, scene.robot.elements(), sv.bisection.epsilon);
    let ns: Vec<usize> = if n0 == 0 {
        vec![]
    } else {
        vec![n0.saturating_sub(2).max(1), n0 + 3]
            .into_iter()
            .filter(|&n| n != n0)
            .collect()
    };
    let distinct = |v: Vec<usize>| {
        let mut out: Vec<usize> = vec![];
        for x in v.into_iter().map(|x| x.max(1)) {
            if !out.contains(&x) {
                out.push(x);
            }
        }
        out
    };
    let mut out = vec![];
    let base = |method, steps, epsilon, elements, rtol, vary| Setting {
        method,
        steps,
        epsilon,
        elements,
        rtol,
        vary,
    };
    for method in SweepMethod::all() {
        match method {
            // The stable inverse is not swept: its windows and grid are its own (rows from
            // −T_pre), and its error against cost is docs/stable.md's study.
            SweepMethod::Inverse(InverseSolver::Stable) => continue,
            SweepMethod::Inverse(InverseSolver::Horizon) => {
                if scene.trajectory.is_none() {
                    continue;
                }
                for m in distinct(vec![m0.min(50), m0.min(100)]) {
                    out.push(base(method, m, None, n0, None, "steps"));
                }
            }
            SweepMethod::Inverse(InverseSolver::Bisection) => {
                if scene.trajectory.is_none() {
                    continue;
                }
                for m in distinct(vec![m0 / 4, m0 / 2, m0, 2 * m0]) {
                    out.push(base(method, m, Some(e0), n0, None, "steps"));
                }
                // Rounded to 12 digits so that 100·1e-6 is written 1e-4.
                for e in [1000.0 * e0, 100.0 * e0, 10.0 * e0].map(round12) {
                    out.push(base(method, m0, Some(e), n0, None, "epsilon"));
                }
                for &n in &ns {
                    out.push(base(method, m0, Some(e0), n, None, "elements"));
                }
            }
            SweepMethod::GeneralizedAlpha => {
                for m in distinct(vec![m0 / 2, m0, 2 * m0, 4 * m0, 8 * m0]) {
                    out.push(base(method, m, None, n0, None, "steps"));
                }
                for &n in &ns {
                    out.push(base(method, 2 * m0, None, n, None, "elements"));
                }
            }
            SweepMethod::Dopri5 => {
                for r in [1e-3, 1e-5, 1e-7, 1e-9] {
                    out.push(base(method, m0, None, n0, Some(r), "rtol"));
                }
                for &n in &ns {
                    out.push(base(method, m0, None, n, Some(1e-7), "elements"));
                }
            }
        }
    }
    Ok(out)
}

fn round12(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// Parses `--shard K/N` into (K, N), 1 ≤ K ≤ N.
pub fn parse_shard(text: &str) -> Result<(usize, usize), SweepError> {
    let err = || SweepError::Shard { text: text.into() };
    let (k, n) = text.split_once('/').ok_or_else(err)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| err())?,
        n.trim().parse().map_err(|_| err())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(err());
    }
    Ok((k, n))
}

/// One row of the sweep CSV ([`COLUMNS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The setting it ran.
    pub setting: Setting,
    /// Its index in the plan.
    pub index: usize,
    /// Wall time of the run itself \[s\].
    pub wall_s: f64,
    /// max |χ_run − χ_ref| \[m\].
    pub max_tip_error: f64,
    /// RMS |χ_run − χ_ref| \[m\].
    pub rms_tip_error: f64,
    /// max δ (eq. 21) \[m\], inverse only.
    pub max_delta: Option<f64>,
    /// Forward integrations (inverse) or integrator steps (forward).
    pub forward_steps: usize,
    /// Bisection steps that hit the iteration cap.
    pub failed_steps: usize,
    /// Integrator substeps per grid step.
    pub substeps: usize,
    /// Time of the last row \[s\].
    pub t_stop: f64,
    /// Empty if the run reached T, else the short cause.
    pub stop: String,
    /// max |χ(t_i) − tip| of the replay (inverse) or of the run (forward) \[m\].
    pub path_max_error: Option<f64>,
    /// RMS of the same \[m\].
    pub path_rms_error: Option<f64>,
    /// Time of the reference run's last row \[s\]: the tip errors cover \[0, min(t_stop,
    /// ref_t_stop)\].
    pub ref_t_stop: f64,
}

/// One sweep row as the CSV writes and reads it: the fields are [`COLUMNS`], in order
/// (an empty cell is a setting's or a result's absence).
#[allow(missing_docs)]
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepRecord {
    pub method: String,
    pub steps: usize,
    pub epsilon: Option<f64>,
    pub elements: usize,
    pub wall_s: f64,
    pub max_tip_error: f64,
    pub rms_tip_error: f64,
    pub max_delta: Option<f64>,
    pub forward_steps: usize,
    pub failed_steps: usize,
    pub rtol: Option<f64>,
    pub substeps: usize,
    pub t_stop: f64,
    pub stop: String,
    pub path_max_error: Option<f64>,
    pub path_rms_error: Option<f64>,
    pub vary: String,
    pub ref_t_stop: f64,
    pub setting: usize,
}

impl From<&SweepRow> for SweepRecord {
    fn from(r: &SweepRow) -> SweepRecord {
        let s = &r.setting;
        SweepRecord {
            method: s.method.name().to_string(),
            steps: s.steps,
            epsilon: s.epsilon,
            elements: s.elements,
            wall_s: r.wall_s,
            max_tip_error: r.max_tip_error,
            rms_tip_error: r.rms_tip_error,
            max_delta: r.max_delta,
            forward_steps: r.forward_steps,
            failed_steps: r.failed_steps,
            rtol: s.rtol,
            substeps: r.substeps,
            t_stop: r.t_stop,
            stop: r.stop.clone(),
            path_max_error: r.path_max_error,
            path_rms_error: r.path_rms_error,
            vary: s.vary.to_string(),
            ref_t_stop: r.ref_t_stop,
            setting: r.index,
        }
    }
}

impl SweepRow {
    /// One line for a progress report: method, grid, elements, wall time, where it stopped.
    pub fn describe(&self) -> String {
        format!(
            "{} m = {} n = {}: {:.3} s{}",
            self.setting.method.name(),
            self.setting.steps,
            self.setting.elements,
            self.wall_s,
            if self.stop.is_empty() {
                String::new()
            } else {
                format!(", stopped at t = {:.6} s ({})", self.t_stop, self.stop)
            }
        )
    }
}

/// A tip history: (t \[s\], χ \[m\]) on a grid.
type TipHistory = Vec<(f64, [f64; 2])>;

/// Max and RMS of |a(t_i) − b(t_i)| over a's samples inside b's span, b interpolated
/// linearly; non-finite samples are skipped.
fn compare(a: &TipHistory, b: &TipHistory) -> (f64, f64) {
    let t_end = b.last().map_or(0.0, |x| x.0);
    let slack = 1e-9 * t_end.abs().max(1.0);
    let (mut max, mut sum, mut count) = (0.0f64, 0.0, 0usize);
    for &(t, p) in a {
        if t > t_end + slack {
            break;
        }
        let k = b.partition_point(|x| x.0 < t - slack);
        let q = if k >= b.len() {
            continue;
        } else if (b[k].0 - t).abs() <= slack || k == 0 {
            b[k].1
        } else {
            let (t0, p0) = b[k - 1];
            let (t1, p1) = b[k];
            let w = (t - t0) / (t1 - t0);
            [p0[0] + w * (p1[0] - p0[0]), p0[1] + w * (p1[1] - p0[1])]
        };
        let e = (p[0] - q[0]).hypot(p[1] - q[1]);
        if e.is_finite() {
            max = max.max(e);
            sum += e * e;
            count += 1;
        }
    }
    (max, (sum / count.max(1) as f64).sqrt())
}

/// Max and RMS of |χ(t_i) − tip_i| over finite samples \[m\].
fn path_error(scene: &Scene, tips: &TipHistory) -> Option<(f64, f64)> {
    let traj = scene.trajectory.as_ref()?;
    let desired: TipHistory = tips
        .iter()
        .map(|&(t, _)| (t, traj.derivatives(t).0))
        .collect();
    Some(compare(tips, &desired))
}

/// What one run produced, before the reference comparison.
struct RunResult {
    tips: TipHistory,
    wall: f64,
    max_delta: Option<f64>,
    forward_steps: usize,
    failed_steps: usize,
    substeps: usize,
    stop: String,
    path: Option<(f64, f64)>,
}

fn model_of(scene: &Scene) -> Result<Model, SweepError> {
    Model::from_robot(&scene.robot).map_err(|e| SweepError::Model {
        file: scene.source.clone(),
        cause: e,
    })
}

/// Replays an inverse run's held forces with generalized-α at `substeps` substeps; returns its
/// tip history.
fn replay(
    scene: &Scene,
    model: &Model,
    rows: &[crate::inverse::InverseRow],
    substeps: usize,
) -> Result<TipHistory, SweepError> {
    let Some(last) = rows.last() else {
        return Ok(vec![]);
    };
    if rows.len() < 2 {
        return Ok(vec![(last.t, last.tip)]);
    }
    let traj = run::trajectory(scene, "a replay")?;
    let (p, v, a) = traj.derivatives(0.0);
    let st = crate::rigid::joint_state(&model.geometry, scene.robot.joints.branch, 0.0, [p, v, a])
        .map_err(|e| RunError::Ik {
            file: scene.source.clone(),
            cause: e,
        })?;
    let drive = JointDrive::Forces(ForceInput::Table {
        t: rows.iter().map(|r| r.t).collect(),
        f: rows.iter().map(|r| r.f).collect(),
        linear: false,
    });
    let grid = Grid {
        duration: last.t,
        steps: rows.len() - 1,
        substeps,
        control: None,
        before: 0,
        after: 0,
    };
    let rho = run::solver(scene, "a replay")?.integration.rho_inf;
    let mut stepper = Method::GeneralizedAlpha { rho_inf: rho }.stepper();
    let o = Simulation::new(model, &drive).run(stepper.as_mut(), grid, st.q, st.qd, &mut |_| {});
    Ok(o.rows.iter().map(|r| (r.t, r.tip)).collect())
}

fn run_setting(scene: &Scene, s: &Setting, replay_path: bool) -> Result<RunResult, SweepError> {
    let mut scene = run::with_elements(scene, s.elements);
    if s.method == SweepMethod::Inverse(InverseSolver::Horizon) {
        scene = horizon_scene(&scene);
    }
    let model = model_of(&scene)?;
    match s.method {
        SweepMethod::Inverse(solver) => {
            let eps = s
                .epsilon
                .unwrap_or(run::solver(&scene, "a sweep")?.bisection.epsilon);
            let substeps = match solver {
                InverseSolver::Bisection => {
                    run::bisection_settings(&scene, &model, s.steps, eps)?.substeps
                }
                InverseSolver::Horizon => run::horizon_settings(&scene, &model, s.steps)?.substeps,
                InverseSolver::Stable => run::stable_settings(&scene, &model, s.steps)?.substeps,
            };
            let (o, wall) = run::inverse(&scene, &model, solver, s.steps, eps)?;
            let tips: TipHistory = o.rows.iter().map(|r| (r.t, r.tip)).collect();
            let path = if replay_path {
                let rep = replay(&scene, &model, &o.rows, 4 * substeps)?;
                path_error(&scene, &rep)
            } else {
                None
            };
            Ok(RunResult {
                tips,
                wall,
                max_delta: Some(o.max_delta()),
                forward_steps: o.forward_integrations,
                failed_steps: o.failed_steps,
                substeps,
                stop: o
                    .failure
                    .as_ref()
                    .map(|e| run::inverse_stop_kind(e).to_string())
                    .unwrap_or_default(),
                path,
            })
        }
        SweepMethod::GeneralizedAlpha | SweepMethod::Dopri5 => {
            let sv = run::solver(&scene, "a sweep")?;
            let method = match s.method {
                SweepMethod::Dopri5 => {
                    let r = s.rtol.unwrap_or(sv.integration.explicit_rtol());
                    Method::Explicit {
                        pair: Pair::Dopri5,
                        rtol: r,
                        atol: r / 100.0,
                    }
                }
                _ => Method::GeneralizedAlpha {
                    rho_inf: sv.integration.rho_inf,
                },
            };
            let drive = run::forward_drive(&scene, &model)?;
            let (o, wall) = run::forward(&scene, &model, &drive, method, s.steps, 1)?;
            let tips: TipHistory = o.rows.iter().map(|r| (r.t, r.tip)).collect();
            Ok(RunResult {
                path: path_error(&scene, &tips),
                tips,
                wall,
                max_delta: None,
                forward_steps: o.counters.steps,
                failed_steps: 0,
                substeps: 1,
                stop: o
                    .failure
                    .as_ref()
                    .map(|e| run::forward_stop_kind(e).to_string())
                    .unwrap_or_default(),
            })
        }
    }
}

/// The reference setting for a row: the same kind of run, converged, at the same n.
fn reference_of(scene: &Scene, s: &Setting) -> Result<Setting, SweepError> {
    let sv = run::solver(scene, "a sweep")?;
    Ok(match s.method {
        SweepMethod::Inverse(InverseSolver::Horizon) => Setting {
            method: s.method,
            steps: sv.steps.min(200),
            epsilon: None,
            elements: s.elements,
            rtol: None,
            vary: "reference",
        },
        SweepMethod::Inverse(InverseSolver::Bisection) => Setting {
            method: s.method,
            steps: 4 * sv.steps,
            epsilon: Some(sv.bisection.epsilon / 10.0),
            elements: s.elements,
            rtol: None,
            vary: "reference",
        },
        _ => Setting {
            method: SweepMethod::Dopri5,
            steps: 8 * sv.steps,
            epsilon: None,
            elements: s.elements,
            rtol: Some(REFERENCE_RTOL),
            vary: "reference",
        },
    })
}

/// Runs the settings of `plan` that fall in shard (K, N) (all with (1, 1)), each compared with
/// its reference; `progress(done, total, row)` after each row.
pub fn sweep(
    scene: &Scene,
    plan: &[Setting],
    shard: (usize, usize),
    progress: &mut dyn FnMut(usize, usize, &SweepRow),
) -> Result<Vec<SweepRow>, SweepError> {
    let (k, n) = shard;
    let mine: Vec<(usize, &Setting)> = plan
        .iter()
        .enumerate()
        .filter(|(i, _)| i % n == k - 1)
        .collect();
    let mut refs: HashMap<(SweepMethod, usize), TipHistory> = HashMap::new();
    let mut out = vec![];
    for (done, (index, s)) in mine.iter().enumerate() {
        let r = reference_of(scene, s)?;
        let key = (r.method, r.elements);
        let reference = match refs.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(run_setting(scene, &r, false)?.tips)
            }
        };
        let ref_t_stop = reference.last().map_or(0.0, |x| x.0);
        let res = run_setting(scene, s, true)?;
        let (max, rms) = compare(&res.tips, reference);
        let row = SweepRow {
            setting: **s,
            index: *index,
            wall_s: res.wall,
            max_tip_error: max,
            rms_tip_error: rms,
            max_delta: res.max_delta.filter(|x| x.is_finite()),
            forward_steps: res.forward_steps,
            failed_steps: res.failed_steps,
            substeps: res.substeps,
            t_stop: res.tips.last().map_or(0.0, |x| x.0),
            stop: res.stop,
            path_max_error: res.path.map(|p| p.0),
            path_rms_error: res.path.map(|p| p.1),
            ref_t_stop,
        };
        progress(done + 1, mine.len(), &row);
        out.push(row);
    }
    Ok(out)
}

/// The CSV text of `rows` (header included).
pub fn to_csv(rows: &[SweepRecord]) -> Result<Vec<u8>, SweepError> {
    crate::output::rows::to_csv(rows).map_err(|e| SweepError::Merge {
        file: "sweep".into(),
        message: e.to_string(),
    })
}

/// The records of `rows`, for [`to_csv`] and the plot.
pub fn records(rows: &[SweepRow]) -> Vec<SweepRecord> {
    rows.iter().map(SweepRecord::from).collect()
}

/// Joins sweep CSVs (`(file name, text)`): every header must equal the first's, and the rows
/// are sorted by their `setting` index; a setting that appears twice is an error naming the
/// file.
pub fn merge(inputs: &[(String, String)]) -> Result<Vec<SweepRecord>, SweepError> {
    let Some((first_name, first)) = inputs.first() else {
        return Err(SweepError::Merge {
            file: "<none>".into(),
            message: "no input files".into(),
        });
    };
    let header = |name: &str, text: &str| -> Result<csv::StringRecord, SweepError> {
        csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes())
            .headers()
            .cloned()
            .map_err(|e| SweepError::Merge {
                file: name.to_string(),
                message: e.to_string(),
            })
    };
    let head = header(first_name, first)?;
    if !head.iter().any(|c| c == "setting") {
        return Err(SweepError::Merge {
            file: first_name.clone(),
            message: "header has no column `setting` (not a flexlink sweep CSV)".into(),
        });
    }
    let mut rows: Vec<(SweepRecord, &str)> = vec![];
    for (name, text) in inputs {
        if header(name, text)? != head {
            return Err(SweepError::Merge {
                file: name.clone(),
                message: format!("header differs from that of {first_name}"),
            });
        }
        let records: Vec<SweepRecord> =
            crate::output::rows::read_csv(text, name).map_err(|e| SweepError::Merge {
                file: name.clone(),
                message: e.to_string(),
            })?;
        for r in records {
            if let Some((_, prev)) = rows.iter().find(|(p, _)| p.setting == r.setting) {
                return Err(SweepError::Merge {
                    file: name.clone(),
                    message: format!("setting {} also in {prev}", r.setting),
                });
            }
            rows.push((r, name));
        }
    }
    rows.sort_by_key(|(r, _)| r.setting);
    Ok(rows.into_iter().map(|(r, _)| r).collect())
}
