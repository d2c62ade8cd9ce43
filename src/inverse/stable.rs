//! The stable inverse (`flexlink inverse --solver stable`, the default; SPEC §2): exact tip
//! tracking on \[0, T\] with pre-actuation over \[−T_pre, 0\] and post-actuation over
//! \[T, T + T_post\].
//!
//! Tip tracking of the flexible arm is non-minimum-phase (the unstable zeros of
//! [`super::zeros`]): its causal inverse (the paper's algorithm) grows like e^{σt}, and its
//! bounded inverse is non-causal (Devasia, Chen & Paden 1996; Kwon & Book 1994; Bayo 1987,
//! Moulin & Bayo 1991): the forces start before the path does, while the unstable part of the
//! zero dynamics builds up towards the state that exact tracking needs at t = 0, and go on
//! after T while the stable part decays.
//!
//! # Problem
//! On the grid extended to both windows, t_j = −n_pre·Δt … T + n_post·Δt, the held forces F_j
//! minimize
//!
//! Σ_j w_j²·|χ(t_j) − χ^C(t_j)|² + λ·ℓ²·Σ_j Σ_k ((F_jk − F_{j−1,k})/s_k)²,
//!
//! with χ the path on \[0, T\] and the path continued (the trajectory's formula) in the windows,
//! w_j = 1 on \[0, T\] and after T, 0 before 0 ([`WINDOW_WEIGHTS`]), ℓ = L1 + L2 and s_k the RMS rigid force; the arm
//! starts at −n_pre·Δt on the rigid motion along the path continued back (rigid IK of χ, χ̇
//! there), undeformed. Unlike the fixed-start least squares of [`super::horizon`], this problem
//! has a (nearly) zero residual: exact tracking exists because the window before 0 lets the
//! unstable zero dynamics start from (nearly) zero — the start's mismatch has decayed to
//! [`super::zeros::WINDOW_DECAY`] across the window — and λ = [`DEFAULT_LAMBDA`] only keeps the
//! forces from chattering at the grid frequency (the zero near −1 of a zero-order-hold-sampled
//! output of relative degree 2). The iteration then reaches the tracking tolerance where the
//! fixed-start problem stops at its cap (C_PR: 24 iterations to 10 µm; docs/stable.md).
//!
//! # Method
//! The iteration of [`super::horizon`] in its [`Mode::Stable`]: Levenberg–Marquardt steps from
//! the rigid forces along the extended path, each the minimizer of the linearized cost by a
//! Riccati recursion over the grid (exact generalized-α linearization of every substep, hub
//! events included), tried as a closed-loop run (iLQR) on the real simulator, one phase at the
//! solver's substeps ([`default_substeps`]). Converged when the tip is within
//! [`TRACKING_TOLERANCE`]·(L1 + L2) of the path on \[0, T\]; stalled (reported) when an
//! accepted step lowers the cost by less than [`TOLERANCE`] first; or the cap. While the
//! self-check exceeds [`SELF_CHECK_TARGET`], the solve goes on from its forces at twice the
//! substeps (up to [`MAX_SUBSTEP_FACTOR`]×).
//!
//! # Windows
//! T_pre and T_post come from [`windows`] unless the scene sets them (`solver.pre_actuation`,
//! `solver.post_actuation`).

use super::horizon::{self, HorizonOutcome, Mode, PreStart, Regularization};
use super::zeros::{self, path_zeros, slowest_rates};
use crate::model::Model;
use crate::robot::Branch;
use crate::trajectory::Trajectory;
use nalgebra::Complex;

/// Default λ of the force-increment penalty (`solver.stable_lambda`): 1e-7. On C_PR
/// pre-actuated by 2 s at 10 substeps, λ = 1e-5 leaves 0.105 mm of tip error (the penalty's
/// trade-off at the start), 1e-7 0.008 mm, 1e-9 0.002 mm after a slow tail; on C_RP 1e-9 and
/// 1e-10 do better (0.082, 0.056 mm against 0.34), on PP far worse (5.0, 33 mm against 1.8)
/// (docs/stable.md).
pub const DEFAULT_LAMBDA: f64 = 1e-7;
/// Converged: the tip within this fraction of the reach L1 + L2 of the path at every row of
/// \[0, T\] (1e-5: 10 µm on the 1 m arms of Table 2, five times below the self-check's
/// target, so that what is left is integration error, not the solver's).
pub const TRACKING_TOLERANCE: f64 = 1e-5;
/// Stalled (reported, the answer kept): an accepted step lowering the cost by less than this
/// fraction before the tracking tolerance is met: 1e-3.
pub const TOLERANCE: f64 = 1e-3;
/// The self-check's target, a fraction of max(reach, 1 m): 2e-5 (0.02 mm on Table 2). Above
/// it the solve continues from its forces at twice the substeps, …
pub const SELF_CHECK_TARGET: f64 = 2e-5;
/// … up to this many times the initial substeps: 8.
pub const MAX_SUBSTEP_FACTOR: usize = 8;
/// The weights of the tip residuals in the windows against the path continued (SPEC §2: the
/// desired tip there), before 0 and after T: 0 and 1. After T the tip is tracked as on
/// \[0, T\] (the end is free, so the unstable zero dynamics do not conflict with it). Before 0
/// it is not: the arm starts undeformed at −T_pre, which no exact tracking of the moving path
/// continued is (the tracking motion carries the steady deflection of that motion), so
/// tracking there turns the problem into a large-residual one — on C_PR a weight of 1 leaves
/// 0.55 mm on \[0, T\] and a self-check of 160 mm, a weight growing as (t/T_pre)⁴ from 0 to 1
/// stalls at the cap (docs/stable.md).
pub const WINDOW_WEIGHTS: [f64; 2] = [0.0, 1.0];
/// The largest substep of the stable solver's own integration \[s\]: 0.5 ms, 20 substeps on
/// the 10 ms grids of Table 2. On C_PR the self-check (twice the substeps) is 0.087 mm at
/// 1 ms and 0.019 mm at 0.5 ms (docs/stable.md), against the 0.05 mm asked.
pub const MAX_SUBSTEP: f64 = 5e-4;
/// Default iteration cap per substep level (`solver.stable_max_iterations`): 60.
pub const DEFAULT_MAX_ITERATIONS: usize = 60;
/// The zeros are sampled every this many grid steps of the path while the windows are sized: 5.
pub const ZERO_SAMPLING: usize = 5;
/// The quantile of the sampled slowest rates that sets a window's rate: 0.25, the lower
/// quartile ([`windows`]).
pub const WINDOW_QUANTILE: f64 = 0.25;

/// The default substeps per grid step Δt \[s\]: the larger of `automatic` (the forward
/// simulator's choice, or the scene's `solver.substeps`) and ⌈Δt / [`MAX_SUBSTEP`]⌉.
pub fn default_substeps(automatic: usize, dt: f64) -> usize {
    horizon::substeps_within(automatic, dt, MAX_SUBSTEP)
}

/// The most iterations [`solve`] can make (its progress counts up to this): the cap at the
/// initial substeps and at each doubling up to [`MAX_SUBSTEP_FACTOR`].
pub fn iteration_bound(settings: &Settings) -> usize {
    let doublings = MAX_SUBSTEP_FACTOR.max(1).ilog2() as usize;
    settings.max_iterations * (1 + doublings)
}

/// Settings of the stable inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// T \[s\].
    pub duration: f64,
    /// m.
    pub steps: usize,
    /// IK branch.
    pub branch: Branch,
    /// Generalized-α substeps per grid step (the written forces replay exactly with
    /// `flexlink simulate --substeps` equal to it).
    pub substeps: usize,
    /// ρ∞ of generalized-α.
    pub rho_inf: f64,
    /// λ \[1\].
    pub lambda: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// T_pre \[s\]; `None`: from the zeros ([`windows`]).
    pub pre_actuation: Option<f64>,
    /// T_post \[s\]; `None`: from the zeros.
    pub post_actuation: Option<f64>,
    /// The relative cost decrease below which the iteration has stalled ([`TOLERANCE`]).
    pub tolerance: f64,
    /// The tip residuals' weights in the windows ([`WINDOW_WEIGHTS`]).
    pub window_weights: [f64; 2],
}

/// How a window was sized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sizing {
    /// Set by the scene.
    Scene,
    /// No zero on that side (unstable for T_pre, decaying stable for T_post) along the path:
    /// no window.
    NoZero,
    /// The slowest zero's mode decays to [`zeros::WINDOW_DECAY`] across it.
    Decay,
    /// Bounded by [`zeros::MAX_WINDOW_FACTOR`]·T.
    Capped,
    /// Cut where the path continued leaves the workspace (or link 2 leaves its hub).
    Truncated,
}

/// The windows and the zeros they come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Windows {
    /// The zeros at the path's start t = 0 (sorted by real part) \[1/s\].
    pub zeros: Vec<Complex<f64>>,
    /// T_pre \[s\] (before rounding up to whole grid steps).
    pub pre: f64,
    /// T_post \[s\].
    pub post: f64,
    /// How each was sized.
    pub sizing: [Sizing; 2],
    /// The smallest and the largest unstable rate σ seen along the path \[1/s\] (`None`: no
    /// unstable zero): the first sizes T_pre, the second is how fast the causal inverse
    /// diverges.
    pub unstable_rates: Option<(f64, f64)>,
}

/// Sizes the windows from the zeros along the path (module docs of [`super::zeros`]).
///
/// At the samples t = 0, 5Δt, 10Δt, … T of the path ([`ZERO_SAMPLING`]), the slowest
/// non-marginal unstable rate σ_u(t) and stable rate σ_s(t) of the frozen-time zeros; the
/// window's rate σ* is their lower quartile ([`WINDOW_QUANTILE`]) over the samples that have
/// one, and the window ln(1/[`zeros::WINDOW_DECAY`])/σ*, bounded by [`zeros::MAX_WINDOW_FACTOR`]·T:
/// the time over which the slow zero mode of a quarter of the path decays to 1e-3. Not the
/// minimum: frozen-time zeros of the time-varying arm are indicative only, and at single poses
/// a zero pair nears the imaginary axis (C_PR at t = 0: 0.024 ± 2.33i 1/s; undamped it is
/// marginal there and drops out), which would set an unbounded window or, left out, a far too
/// short one (docs/stable.md). No such zero at any sample: no window.
pub fn windows(
    model: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    duration: f64,
    steps: usize,
) -> Result<Windows, super::InverseError> {
    // The zeros at t = 0, the first sample (its error is the windows' error).
    let start = path_zeros(model, trajectory, branch, 0.0)?;
    let samples = steps.div_ceil(ZERO_SAMPLING).max(1);
    let mut rates: [Vec<f64>; 2] = [vec![], vec![]];
    let mut range: Option<(f64, f64)> = None;
    for i in 0..=samples {
        let t = (duration * (i * ZERO_SAMPLING) as f64 / steps.max(1) as f64).min(duration);
        let sampled = if i == 0 {
            Ok(start.clone())
        } else {
            path_zeros(model, trajectory, branch, t)
        };
        let Ok(z) = sampled else {
            continue;
        };
        let (u, s) = slowest_rates(&z);
        rates[0].extend(u);
        rates[1].extend(s);
        let fastest = z
            .iter()
            .filter(|z| z.re > 0.0 && !zeros::is_marginal(**z))
            .map(|z| z.re)
            .fold(None, |a: Option<f64>, r| Some(a.map_or(r, |a| a.max(r))));
        if let (Some(lo), Some(hi)) = (u, fastest) {
            range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    let size = |mut r: Vec<f64>| -> (f64, Sizing) {
        if r.is_empty() {
            return (0.0, Sizing::NoZero);
        }
        r.sort_by(f64::total_cmp);
        let q = r[((r.len() - 1) as f64 * WINDOW_QUANTILE).round() as usize];
        let w = zeros::window(Some(q), duration);
        if w >= zeros::MAX_WINDOW_FACTOR * duration {
            (w, Sizing::Capped)
        } else {
            (w, Sizing::Decay)
        }
    };
    let [ru, rs] = rates;
    let (pre, s0) = size(ru);
    let (post, s1) = size(rs);
    Ok(Windows {
        zeros: start,
        pre,
        post,
        sizing: [s0, s1],
        unstable_rates: range,
    })
}

/// How many of the `n` grid steps of a window (`side` 0: before 0, 1: after T) the path
/// continued can be followed: the rigid IK of χ, χ̇, χ̈ succeeds at each step's end, and a P
/// joint 2 keeps 0 ≤ d2 ≤ L2.
fn reachable_steps(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    side: usize,
    n: usize,
) -> usize {
    let dt = settings.duration / settings.steps.max(1) as f64;
    let l2 = model.geometry.l2;
    (1..=n)
        .take_while(|&k| {
            let t = if side == 0 {
                -(k as f64) * dt
            } else {
                settings.duration + k as f64 * dt
            };
            crate::rigid::joint_state(
                &model.geometry,
                settings.branch,
                t,
                trajectory.derivatives(t).into(),
            )
            .is_ok_and(|st| model.is_revolute(1) || (0.0..=l2).contains(&st.q[1]))
        })
        .count()
}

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
}

/// Solves the stable inverse on `model` along `trajectory`; `progress(k, cost)` after each
/// iteration k. The windows' error (the zeros at t = 0 not computable) is the outcome's
/// failure.
pub fn solve(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<StableOutcome, super::InverseError> {
    let clock = std::time::Instant::now();
    let reach = model.geometry.l1 + model.geometry.l2;
    let mut w = windows(
        model,
        trajectory,
        settings.branch,
        settings.duration,
        settings.steps,
    )?;
    if let Some(p) = settings.pre_actuation {
        w.pre = p;
        w.sizing[0] = Sizing::Scene;
    }
    if let Some(p) = settings.post_actuation {
        w.post = p;
        w.sizing[1] = Sizing::Scene;
    }
    // A window from the zeros ends where the path continued can no longer be followed (a
    // scene's own window is kept, and its rigid IK error reported).
    let dt = settings.duration / settings.steps.max(1) as f64;
    for side in 0..2 {
        if w.sizing[side] == Sizing::Scene {
            continue;
        }
        let want = if side == 0 { w.pre } else { w.post };
        let n = ((want / dt) * (1.0 - 1e-12)).ceil().max(0.0) as usize;
        let ok = reachable_steps(model, trajectory, settings, side, n);
        if ok < n {
            let cut = ok as f64 * dt;
            if side == 0 {
                w.pre = cut;
            } else {
                w.post = cut;
            }
            w.sizing[side] = Sizing::Truncated;
        }
    }
    let hs = horizon::Settings {
        duration: settings.duration,
        steps: settings.steps,
        branch: settings.branch,
        substeps: settings.substeps,
        rho_inf: settings.rho_inf,
        lambda: settings.lambda,
        regularization: Regularization::Smooth,
        pre_actuation: w.pre,
        pre_start: PreStart::Path,
        max_iterations: settings.max_iterations,
        continuation: 1,
        post_actuation: w.post,
        window_weights: settings.window_weights,
    };
    let out = horizon::solve_mode(
        model,
        trajectory,
        hs,
        Mode::Stable {
            tracking: TRACKING_TOLERANCE * reach,
            stall: settings.tolerance,
            self_check: SELF_CHECK_TARGET * reach.max(1.0),
            max_substeps: MAX_SUBSTEP_FACTOR * settings.substeps,
        },
        progress,
    );
    let solve_wall = clock.elapsed().as_secs_f64();
    let first = out.inverse.rows.first().map_or(0.0, |r| r.t);
    let last = out.inverse.rows.last().map_or(0.0, |r| r.t);
    // Whole grid steps, n·Δt (the rows' own times carry the rounding of T + n·Δt).
    let dt = settings.duration / settings.steps.max(1) as f64;
    let actuation = [
        ((-first).max(0.0) / dt).round() * dt,
        ((last - settings.duration).max(0.0) / dt).round() * dt,
    ];
    // One replay of the forces found at the solver's substeps, timed (its cost unit).
    let forces: Vec<[f64; 2]> = out.inverse.rows.iter().skip(1).map(|r| r.f).collect();
    let replays = match horizon::replay_wall(model, trajectory, hs, &forces) {
        Some(r) if r > 0.0 => solve_wall / r,
        _ => f64::NAN,
    };
    Ok(StableOutcome {
        horizon: out,
        windows: w,
        actuation,
        replays,
    })
}
