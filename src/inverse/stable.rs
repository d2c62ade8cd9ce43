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
//! output of relative degree 2). Gauss–Newton then converges in a few iterations where the
//! fixed-start problem crawls.
//!
//! # Method
//! The iteration of [`super::horizon`] in its [`Mode::Stable`]: Levenberg–Marquardt steps from
//! the rigid forces along the extended path, each the minimizer of the linearized cost by a
//! Riccati recursion over the grid (exact generalized-α linearization of every substep, hub
//! events included), tried as a closed-loop run (iLQR) on the real simulator, one phase at the
//! solver's substeps ([`default_substeps`]), stopping at a relative cost decrease below
//! [`TOLERANCE`] (converged), when stalled, or at the cap (reported).
//!
//! # Windows
//! T_pre and T_post come from [`windows`] unless the scene sets them (`solver.pre_actuation`,
//! `solver.post_actuation`).

use super::horizon::{self, HorizonOutcome, Mode, PreStart, Regularization};
use super::zeros::{self, WINDOW_DECAY, path_zeros, slowest_rates};
use crate::model::Model;
use crate::scene::Branch;
use crate::trajectory::Trajectory;
use nalgebra::Complex;

/// Default λ of the force-increment penalty (`solver.stable_lambda`): 1e-7. On C_PR with
/// T_pre = 2 s and 10 substeps, λ = 1e-5 leaves 0.105 mm of tip error (the penalty's trade-off
/// at the start), 1e-7 0.008 mm, 1e-9 0.002 mm but at a cost floor the iteration approaches
/// slowly (docs/stable.md).
pub const DEFAULT_LAMBDA: f64 = 1e-7;
/// The stopping tolerance on the relative cost decrease of an accepted step: 1e-2. The last
/// iterations only redistribute the pre-actuation forces along directions that the small
/// penalty alone fixes (linear convergence, about 1 % a step on C_PR); where the decrease
/// falls below 1 % the tip errors on \[0, T\] are micrometres (C_PR: 5.7 µm after 19
/// iterations; 4.9 µm after 30; docs/stable.md).
pub const TOLERANCE: f64 = 1e-2;
/// An accepted step whose largest force change is below this fraction of the force scale
/// s_k (the RMS rigid force) ends the iteration as converged: 1e-4.
pub const STEP_TOLERANCE: f64 = 1e-4;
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
/// Default iteration cap (`solver.stable_max_iterations`): 30.
pub const DEFAULT_MAX_ITERATIONS: usize = 30;
/// The zeros are sampled every this many grid steps while a window is sized: 5.
pub const ZERO_SAMPLING: usize = 5;

/// The default substeps per grid step Δt \[s\]: the larger of `automatic` (the forward
/// simulator's choice, or the scene's `solver.substeps`) and ⌈Δt / [`MAX_SUBSTEP`]⌉.
pub fn default_substeps(automatic: usize, dt: f64) -> usize {
    let fine = if dt.is_finite() && dt > 0.0 {
        ((dt / MAX_SUBSTEP) * (1.0 - 1e-12)).ceil().clamp(1.0, 1e5) as usize
    } else {
        1
    };
    automatic.max(fine)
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
    /// The stopping tolerance on the relative cost decrease ([`TOLERANCE`]).
    pub tolerance: f64,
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
    /// The slowest zero's mode decays to [`WINDOW_DECAY`] across it.
    Decay,
    /// Bounded by [`zeros::MAX_WINDOW_FACTOR`]·T before the decay was reached.
    Capped,
    /// Ended where the continued path leaves the workspace (or the hub leaves link 2).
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

/// The slowest unstable (`side` 0) or stable (`side` 1) rate at time `t` of the path
/// continued; `Err(())` where the path or the model has no answer there.
fn rate_at(
    model: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    t: f64,
    side: usize,
) -> Result<Option<f64>, ()> {
    let z = path_zeros(model, trajectory, branch, t).map_err(|_| ())?;
    let (u, s) = slowest_rates(&z);
    Ok(if side == 0 { u } else { s })
}

/// Sizes the windows from the zeros along the path (module docs of [`super::zeros`]).
///
/// T_pre: if some sample of \[0, T\] (every [`ZERO_SAMPLING`] grid steps) has an unstable
/// zero, the smallest T_pre with ∫_{−T_pre}^0 σ_u(t) dt ≥ ln(1/[`WINDOW_DECAY`]) along the path
/// continued back (trapezoid rule on the samples; σ_u(t) the slowest unstable rate at t, 0
/// where there is none): the decay of the slowest unstable mode of the frozen-time zero
/// dynamics across the window. T_post the same forward from T with the slowest stable rate.
/// Each is bounded by [`zeros::MAX_WINDOW_FACTOR`]·T and ends where the continued path leaves
/// the workspace. The error of the zeros at t = 0 is returned (the summary reports them).
pub fn windows(
    model: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    duration: f64,
    steps: usize,
) -> Result<Windows, super::InverseError> {
    let start = path_zeros(model, trajectory, branch, 0.0)?;
    let dt = duration / steps.max(1) as f64;
    let delta = dt * ZERO_SAMPLING as f64;
    let samples = steps.div_ceil(ZERO_SAMPLING);
    let mut any = [false, false];
    let mut range: Option<(f64, f64)> = None;
    for i in 0..=samples {
        let t = (i as f64 * delta).min(duration);
        let Ok(z) = path_zeros(model, trajectory, branch, t) else {
            continue;
        };
        let (u, s) = slowest_rates(&z);
        any[0] |= u.is_some();
        any[1] |= s.is_some();
        let fastest = z
            .iter()
            .filter(|z| z.re > 0.0 && !zeros::is_marginal(**z))
            .map(|z| z.re)
            .fold(None, |a: Option<f64>, r| Some(a.map_or(r, |a| a.max(r))));
        if let (Some(lo), Some(hi)) = (u, fastest) {
            range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    let cap = zeros::MAX_WINDOW_FACTOR * duration;
    let target = (1.0 / WINDOW_DECAY).ln();
    let size = |side: usize| -> (f64, Sizing) {
        if !any[side] {
            return (0.0, Sizing::NoZero);
        }
        let (origin, dir) = if side == 0 {
            (0.0, -1.0)
        } else {
            (duration, 1.0)
        };
        let mut integral = 0.0;
        let mut prev = match rate_at(model, trajectory, branch, origin, side) {
            Ok(r) => r.unwrap_or(0.0),
            Err(()) => return (0.0, Sizing::Truncated),
        };
        let mut k = 0usize;
        loop {
            k += 1;
            let span = k as f64 * delta;
            if span > cap {
                return (cap, Sizing::Capped);
            }
            let t = origin + dir * span;
            let r = match rate_at(model, trajectory, branch, t, side) {
                Ok(r) => r.unwrap_or(0.0),
                Err(()) => return ((k - 1) as f64 * delta, Sizing::Truncated),
            };
            let step = 0.5 * (prev + r) * delta;
            if integral + step >= target {
                // Linear in the last sample interval.
                let frac = if step > 0.0 {
                    (target - integral) / step
                } else {
                    1.0
                };
                return (((k - 1) as f64 + frac) * delta, Sizing::Decay);
            }
            integral += step;
            prev = r;
        }
    };
    let (pre, s0) = size(0);
    let (post, s1) = size(1);
    Ok(Windows {
        zeros: start,
        pre,
        post,
        sizing: [s0, s1],
        unstable_rates: range,
    })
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
        window_weights: WINDOW_WEIGHTS,
    };
    let out = horizon::solve_mode(
        model,
        trajectory,
        hs,
        Mode::Stable {
            tolerance: settings.tolerance,
            step_tolerance: STEP_TOLERANCE,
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
