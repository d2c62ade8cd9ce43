//! The whole-horizon least-squares inverse (`flexlink inverse --solver horizon`), and the
//! machinery the stable inverse ([`crate::inverse::stable`]) runs on ([`Mode::Stable`]).
//!
//! The paper's causal step-by-step inversion ([`super::bisection`]) tracks the tip exactly at
//! each step and so inverts the non-minimum-phase tip dynamics; its elastic response grows
//! without bound. This solver is noncausal: it finds all the held joint forces at once.
//!
//! # Problem
//! Unknowns: the zero-order-hold forces F_j \[N or N·m\] held over (t_{j−1}, t_j], j = 1…P,
//! on the solver grid Δt = T/m (P = m, or m + n_pre with pre-actuation). The start is the
//! inverse solve's fixed start of SPEC §1 (rigid IK of χ(0), χ̇(0), elastic coordinates at rest
//! at zero; consistent accelerations under F^r(0)), the same as the bisection's. The forward
//! model is the real simulator
//! ([`Simulation::trial`](crate::simulate::Simulation::trial): generalized-α with the solver's own
//! substeps [`Settings::substeps`] — `solver.horizon_substeps`, default [`default_substeps`],
//! finer than the forward simulator's automatic choice because the optimizer would otherwise
//! find forces that live on integration error — hub events located exactly). The cost is
//!
//! C(F) = Σ_i |χ(t_i) − χ^C(t_i)|² + λ·ℓ²·Σ_j Σ_k ((F_jk − R_jk)/s_k)²,
//!
//! over the rows i = 1…m (i = 0…m with pre-actuation, where the start tip depends on the
//! forces), with ℓ = L1 + L2 \[m\] the reach, s_k the RMS over the grid of the rigid force
//! component k (a force scale; floored at 1e-3 of the other's) and the reference R:
//! - [`Regularization::Rigid`] (`"rigid"`): R_j = F^r(t_j), the rigid inverse dynamics —
//!   λ = 1 weighs a force deviation of one RMS rigid force like a tip error of one reach;
//! - [`Regularization::Smooth`] (`"smooth"`, default, [`Regularization::DEFAULT`]):
//!   R_j = F_{j−1} (F_0 the start force), a penalty on the force increments per step.
//!
//! # Pre-actuation
//! With `solver.pre_actuation = T_pre` > 0 the arm waits at rest at the start pose (rigid IK
//! of χ(0), q̇ = 0, elastic coordinates zero, held by the static force of the rigid model) at
//! t = −n_pre·Δt, n_pre = ⌈T_pre/Δt⌉, and n_pre extra held forces act before t = 0 (reference:
//! that static force; [`PreStart::Rest`], `solver.pre_actuation_start = "rest"`), or with
//! `"path"` ([`PreStart::Path`], the default) it starts on the rigid motion along the trajectory
//! continued back in time: rigid IK of χ(−n_pre·Δt), q̇ = J⁻¹χ̇ there, elastic coordinates
//! zero, and the pre-actuation forces start from (and are referenced to) the rigid inverse
//! dynamics F^r(t_j) along that continued path, so the elastic state may build up before the
//! tip is measured. The tip is measured from t_0 = 0 on, t_0 included. The output rows stay
//! t_0 … t_m (row 0's force is F^r(0) as SPEC §4 fixes it); the pre-actuation forces are
//! reported in [`HorizonOutcome::pre`].
//!
//! # Linearization
//! Not finite differences of whole runs: each grid step's linearized map
//! dx_j = A_j·dx_{j−1} + B_j·dF_j is the product of the linearized generalized-α substeps (and
//! hub events) that the simulator took ([`linearize`]), and ∂χ^C/∂x is the tip Jacobian at
//! the measured grid points.
//!
//! # Iteration and stopping rule
//! Levenberg–Marquardt from F = F^r, each step the minimizer of the linearized cost plus the
//! stage-wise Marquardt damping μ·diag(Q_uu), found by a Riccati recursion over the causal
//! structure ([`riccati`]; equal to the dense damped normal equations
//! (JᵀJ + WᵀW + Λ)·δ = −g, in O(P·d³) instead of O(P²·d + P³)). The trial run is
//! **closed-loop** (iLQR, Li & Todorov 2004): F_j = F̄_j + k_j + K_j·(z_{j−1} − z̄_{j−1}), the
//! recursion's feedback gains applied to the trial's own deviation from the linearized run,
//! which keeps the open-loop-unstable arm near the linearization where the open-loop step
//! would drift off it; the forces it holds are the trial's forces (written and replayed
//! open-loop like any others). A trial whose cost so far exceeds the current cost is stopped
//! there. A step is accepted only if the simulator's cost decreases (so the accepted costs
//! decrease monotonically), then μ ← μ·max(1/3, 1 − (2ρ − 1)³) with ρ the gain ratio (actual
//! over the linear model's predicted decrease) and ν ← 2, else μ ← ν·μ, ν ← 2ν and retry
//! (Nielsen's update). It stops when an accepted step lowers the cost by less than
//! [`COST_TOLERANCE`] relative (converged), when μ exceeds [`MU_MAX`] (no descent left at the
//! accuracy of the linearization: stalled), or at the iteration cap
//! (`solver.horizon_max_iterations`, default [`DEFAULT_MAX_ITERATIONS`]); each iteration is
//! one linearization.
//!
//! Two phases when the substeps K ≥ 2·[`COARSEN`]: Levenberg–Marquardt first runs on the same
//! problem integrated with ⌈K/[`COARSEN`]⌉ substeps (its rollouts are four times cheaper, but
//! its linearization evaluates the tangent every [`LINEARIZATION_INTERVAL`] as the final
//! phase's does, so an iteration costs about 2/3 of a final one: 0.24 s against 0.37 s on C_PR
//! at K = 40; it ends at a relative decrease below [`COARSE_TOLERANCE`], when stalled, or at
//! the cap), then from its forces at the full K (the stopping rule above). The cap applies to
//! each phase.
//!
//! # Continuation (optional)
//! With W = `solver.horizon_continuation` > 1 ([`Settings::continuation`]), the prefixes
//! \[0, t_{w_j}\], w_j = ⌈j·m/W⌉, j = 1…W − 1 ([`continuation_windows`]) are solved first,
//! in turn, at the coarse substeps (the same cost restricted to the rows and forces up to
//! t_{w_j}; the stopping rule of the coarse phase; the cap per window), each from the forces
//! of the one before; the forces after a prefix are the previous ones shifted by the prefix's
//! last correction, F_j ← F_j + (F_w^new − F_w^old). Default W = 1 (none): see
//! [`DEFAULT_CONTINUATION`] for why.
//!
//! # Self-check
//! The forces found are replayed with [`REFINE`]× the substeps; the largest tip difference from
//! the solver's own run is [`HorizonOutcome::refined_difference`], so that a solution that lives
//! on integration error cannot pass silently.
//!
//! # Files
//! This file holds the settings, the outcome and [`solve`], which runs the phases. The problem
//! itself (its data, forward runs, residuals and linearization about a run) is in `problem.rs`,
//! the iteration in `levenberg_marquardt.rs`, the one-step maps in [`linearize`] and the
//! Gauss–Newton subproblem's recursion in [`riccati`].

mod levenberg_marquardt;
pub mod linearize;
mod problem;
pub mod riccati;

use super::InverseOutcome;
use super::bisection::row;
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::model::Model;
use crate::rigid::RigidRow;
use crate::robot::Branch;
use crate::trajectory::Trajectory;
use problem::{Problem, Run};

/// Default λ \[1\] (see the module docs): 1e-5 — with the default smooth reference, a force
/// increment of one RMS rigid force over one grid step costs as much as a tip error of
/// √λ ≈ 3.2e-3 reach (3.2 mm on the 1 m arms of Table 2). Tuned on Table 2 at 40 substeps
/// with the open-loop trials of earlier revisions: on C_RP 1e-5 gave 0.72 mm max tip error
/// (1e-3: 1.97 mm); on C_PR (single phase) 1e-5 33 mm, 1e-3 39 mm, 1e-7 47 mm. With the
/// closed-loop solver C_PR is sensitive to it (1e-6 and 1e-4: 26–35 mm depending on the build,
/// the fixed-start C_PR solve being chaotic in the rounding; docs/horizon.md).
pub const DEFAULT_LAMBDA: f64 = 1e-5;
/// The largest integration substep the default [`default_substeps`] allows \[s\]: 0.25 ms,
/// 40 substeps on the 10 ms grids of Table 2. From the convergence study on C_PR (docs/integration-step.md):
/// for the same forces, the tip at K and 2K substeps differs by 8.2, 1.8, 0.68 and 0.30 mm at
/// K = 10, 20, 40, 80 (1 ms … 0.125 ms), and the forces solved at K = 40 replay at 80 within
/// 1 mm.
pub const MAX_SUBSTEP: f64 = 2.5e-4;

/// The default generalized-α substeps per grid step Δt \[s\] of the horizon solver
/// (`solver.horizon_substeps`): the larger of `automatic` (the forward simulator's choice
/// from the highest vibration frequency, or the scene's `solver.substeps`) and
/// ⌈Δt / [`MAX_SUBSTEP`]⌉.
pub fn default_substeps(automatic: usize, dt: f64) -> usize {
    substeps_within(automatic, dt, MAX_SUBSTEP)
}

/// The larger of `automatic` and ⌈Δt / `max_substep`⌉ substeps per grid step of `dt` \[s\]
/// (1 for a non-positive or non-finite Δt, at most 10⁵).
pub fn substeps_within(automatic: usize, dt: f64, max_substep: f64) -> usize {
    let fine = if dt.is_finite() && dt > 0.0 {
        ((dt / max_substep) * (1.0 - 1e-12)).ceil().clamp(1.0, 1e5) as usize
    } else {
        1
    };
    automatic.max(fine)
}

/// The longest time \[s\] over which the linearization reuses one evaluation of the residual
/// Jacobians R_Q, R_V ([`linearize::grid_step_map`]'s `refresh` = [`refresh_substeps`]): 1 ms.
/// Each evaluation is reused over its block of substeps, an approximation of relative size the
/// state's change over the block that leaves the Gauss–Newton iteration inexact but the cost
/// exact — and the iteration is sensitive to it. Max tip error / self-check \[mm\] at K = 40,
/// 30 + 30 iterations (docs/horizon.md), on C_PR, C_PR undamped and C_PR with n = 8:
/// 10 ms 32.9 (stops early, "converged" to the inexact model) on C_PR; 5 ms 17.2 on C_PR;
/// 2 ms 3.4 / 0.11, 25 / 30 (stalled, forces on integration error), 13 / 0.17 (stalled);
/// 1 ms 2.9 / 0.28, 10.0 / 0.17, 3.2 / 0.41; 0.5 ms 14.5 / 0.08, 9.2 / 0.09, 3.8 / 0.11;
/// every substep (exact) 2.6 / 0.70, 3.3 / 0.51, 3.0 / 0.10 (the C_PR figures move with the
/// rounding, docs/horizon.md) — not monotone (a nonconvex
/// problem, stopped at its cap), 1 ms the cheapest that held all three within 10 mm, at about
/// 1.6× the cost of 2 ms and half that of the exact linearization. A time, not a count per
/// grid step, so that a coarser grid (m = 100: 40 ms steps) is linearized as finely.
pub const LINEARIZATION_INTERVAL: f64 = 1e-3;

/// Substeps per evaluation of R_Q, R_V for `substeps` substeps per grid step of `dt` \[s\]:
/// the most whose span stays within [`LINEARIZATION_INTERVAL`], at least 1.
pub fn refresh_substeps(dt: f64, substeps: usize) -> usize {
    let h = dt / substeps.max(1) as f64;
    if h.is_nan() || h <= 0.0 {
        return 1;
    }
    ((LINEARIZATION_INTERVAL / h) * (1.0 + 1e-9))
        .floor()
        .clamp(1.0, 1e6) as usize
}

/// The coarse phase integrates with ⌈K / this⌉ substeps (K the solver's, when K ≥ 2·this):
/// 4: rollouts four times cheaper, iterations about 1.5× cheaper (the linearization evaluates as
/// many tangents in both phases; module docs), and they do most of the descent.
pub const COARSEN: usize = 4;
/// The coarse phase ends when an accepted step lowers its cost by less than this (1e-4
/// relative); the final phase at the full substeps then corrects the forces for the finer
/// integration.
pub const COARSE_TOLERANCE: f64 = 1e-4;

/// Continuation windows of the stable inverse when the open loop of the rigid forces fails
/// (its prefixes \[−T_pre, j·T/W\], j = 1…W − 1, solved first).
pub const STABLE_CONTINUATION: usize = 4;

/// Default continuation windows W (`solver.horizon_continuation`): 1, none. On C_PR (K = 40)
/// W = 4 ended far worse than none (with the open-loop trials of earlier revisions: 60.5 mm
/// max tip error against 22.3 mm): each prefix's solution leaves the unstable link deformed at
/// its end, the extension then starts from a
/// cost of 0.27 … 12 m², and Levenberg–Marquardt settles in a basin with |w_tip| up to 3.6 m.
pub const DEFAULT_CONTINUATION: usize = 1;
/// Default iteration cap (per phase): 30.
pub const DEFAULT_MAX_ITERATIONS: usize = 30;
/// An accepted step that lowers the cost by less than this fraction (1e-6: the tip errors then
/// change by less than 5e-7 of themselves) ends the iteration as converged.
pub const COST_TOLERANCE: f64 = 1e-6;
/// Initial Marquardt damping μ (relative to diag(JᵀJ + WᵀW)).
pub const MU_INITIAL: f64 = 1e-4;
/// Smallest μ kept (below it the step is Gauss–Newton to rounding).
pub const MU_MIN: f64 = 1e-10;
/// μ beyond which no descent is left (stalled).
pub const MU_MAX: f64 = 1e8;
/// The self-check's refinement of the substeps and its warning threshold, shared with the
/// paper's algorithm ([`super::replay`]).
pub use super::replay::{REFINE, SELF_CHECK_WARNING};

/// The reference of the force penalty (`solver.horizon_regularization`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regularization {
    /// |F_j − F^r(t_j)|².
    Rigid,
    /// |F_j − F_{j−1}|².
    Smooth,
}

impl Regularization {
    /// The default reference (`solver.horizon_regularization` absent): [`Regularization::Smooth`]
    /// — a penalty on the increments keeps the held forces from chattering at the grid
    /// frequency, which excites link 2's high modes where the integration is least accurate
    /// (measured with the open-loop trials of earlier revisions: on C_PR the rigid reference's
    /// solution replays 23 mm off at doubled substeps, the smooth one's 0.56 mm).
    pub const DEFAULT: Regularization = Regularization::Smooth;
    /// Every reference with its name in `solver.horizon_regularization`.
    pub const NAMED: &'static [(&'static str, Regularization)] = &[
        ("rigid", Regularization::Rigid),
        ("smooth", Regularization::Smooth),
    ];
}

/// Where a pre-actuated solve starts at t = −n_pre·Δt (`solver.pre_actuation_start`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreStart {
    /// At rest at the start pose (rigid IK of χ(0), q̇ = 0), held by the rigid static force.
    Rest,
    /// On the rigid motion along the trajectory continued back in time: rigid IK of
    /// χ(−n_pre·Δt), q̇ = J⁻¹χ̇ there, forces and reference F^r(t) along it.
    Path,
}

impl PreStart {
    /// The default (`solver.pre_actuation_start` absent): [`PreStart::Path`] — on C_PR
    /// (K = 40) T_pre = 2 s from the path gives 0.105 mm max tip error, while from rest (with
    /// the open-loop trials of earlier revisions) the arm swings wildly before t = 0
    /// (T_pre = 1 s at K = 10: 160 mm, |w_tip| 4.8 m; docs/horizon.md).
    pub const DEFAULT: PreStart = PreStart::Path;
    /// Every start with its name in `solver.pre_actuation_start`.
    pub const NAMED: &'static [(&'static str, PreStart)] =
        &[("rest", PreStart::Rest), ("path", PreStart::Path)];
}

/// Settings of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// T \[s\].
    pub duration: f64,
    /// m.
    pub steps: usize,
    /// IK branch.
    pub branch: Branch,
    /// Generalized-α substeps per grid step of the solver's own integration (the written
    /// forces replay exactly with `flexlink simulate --substeps` equal to it).
    pub substeps: usize,
    /// ρ∞ of generalized-α.
    pub rho_inf: f64,
    /// λ \[1\].
    pub lambda: f64,
    /// The force penalty's reference.
    pub regularization: Regularization,
    /// T_pre \[s\], ≥ 0 (rounded up to whole grid steps).
    pub pre_actuation: f64,
    /// Where a pre-actuated solve starts.
    pub pre_start: PreStart,
    /// T_post \[s\], ≥ 0 (rounded up to whole grid steps): held forces after t = T.
    pub post_actuation: f64,
    /// The weights of the tip residuals in the windows before 0 and after T against the path
    /// continued (0: the tip is not measured there, as in the horizon solver).
    pub window_weights: [f64; 2],
    /// Iteration cap (per phase and per continuation window).
    pub max_iterations: usize,
    /// W, the continuation windows (`solver.horizon_continuation`, default
    /// [`DEFAULT_CONTINUATION`]): before the whole horizon, the prefixes
    /// \[0, j·T/W\], j = 1…W − 1, are solved in turn at the coarse substeps; 1 = none.
    pub continuation: usize,
}

/// Why the iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The relative cost decrease fell below [`COST_TOLERANCE`].
    Converged,
    /// μ exceeded [`MU_MAX`] without a decrease.
    Stalled,
    /// The iteration cap.
    IterationCap,
    /// The first forward run failed (see the outcome's failure).
    Failed,
}

impl Stop {
    /// A short name for the summary.
    pub fn name(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::Stalled => "stalled",
            Stop::IterationCap => "iteration cap",
            Stop::Failed => "failed",
        }
    }
}

/// The result: the rows in the paper's algorithm's form, and the solver's own figures.
#[derive(Clone, Debug)]
pub struct HorizonOutcome {
    /// Rows t_0 … t_m (`iterations`: the LM iterations, 0 on row 0; `integrations`: the
    /// forward integrations of that grid step).
    pub inverse: InverseOutcome,
    /// Levenberg–Marquardt iterations (Jacobians formed), both phases.
    pub iterations: usize,
    /// Of those, the iterations of the coarse phase (see the module docs).
    pub coarse_iterations: usize,
    /// The accepted costs of the final phase at the solver's substeps, the first at the forces
    /// it starts from (the coarse phase's, or the reference forces without one) \[m²\].
    pub costs: Vec<f64>,
    /// Why it stopped.
    pub stop: Stop,
    /// The pre-actuation forces (t_j, F_j), t_j = −(n_pre − j)·Δt, j = 1…n_pre (each held
    /// over (t_j − Δt, t_j]); empty without pre-actuation.
    pub pre: Vec<(f64, [f64; 2])>,
    /// max_i |χ^C(t_i) − χ^refined(t_i)| \[m\]: the tip of the solver's run against a replay
    /// of its forces with [`REFINE`]× the substeps; `None` if that replay failed.
    pub refined_difference: Option<f64>,
    /// Forward runs of the whole horizon (the last is the self-check).
    pub rollouts: usize,
    /// With a coarse phase: its final cost at its own substeps and the cost of the same forces
    /// at the solver's \[m²\] (the final phase's start). On C_PR every run that missed the
    /// targets had a factor of 7–250 between them, but so had held-out runs that met them
    /// easily (RR, n = 8: 52 at a cost of 7e-6 m²), so it is reported, not judged (docs/horizon.md).
    pub coarse_transfer: Option<(f64, f64)>,
    /// The substeps per grid step of the forces' final run (the settings' unless the stable
    /// mode raised them for its self-check): the value `flexlink simulate --substeps` needs.
    pub substeps: usize,
}

/// The prefixes of the continuation, in grid steps of the m-step horizon: j·m/W for
/// j = 1…W − 1 (W = `windows`, none for W ≤ 1), each at least one step, ascending, distinct.
pub fn continuation_windows(m: usize, windows: usize) -> Vec<usize> {
    let mut v: Vec<usize> = vec![];
    for j in 1..windows {
        let w = (j * m).div_ceil(windows).clamp(1, m);
        if w < m && !v.contains(&w) {
            v.push(w);
        }
    }
    v
}

/// The substeps of each Levenberg–Marquardt phase for the solver's `substeps` K (module docs):
/// ⌈K/[`COARSEN`]⌉ then K when K ≥ 2·[`COARSEN`], else K alone.
pub fn phase_substeps(substeps: usize) -> Vec<usize> {
    let k = substeps.max(1);
    if k >= 2 * COARSEN {
        vec![k.div_ceil(COARSEN), k]
    } else {
        vec![k]
    }
}

/// The most iterations [`solve`] can make (its progress counts up to this): the cap for each
/// Levenberg–Marquardt solve, i.e. each continuation prefix and each phase.
pub fn iteration_bound(settings: &Settings) -> usize {
    let prefixes = continuation_windows(settings.steps, settings.continuation).len();
    settings.max_iterations * (prefixes + phase_substeps(settings.substeps).len())
}

/// How [`solve_mode`] runs the problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// The whole-horizon least squares: continuation, the coarse and the final phase, rows
    /// t_0 … t_m, the pre-actuation forces apart.
    Horizon,
    /// The stable inverse's solve ([`crate::inverse::stable`]): one phase at the solver's
    /// substeps, converged when the path is tracked to `tracking`, then again at twice the
    /// substeps from its forces while the self-check exceeds `self_check`; rows (and the
    /// self-check) on the whole grid, the windows included.
    Stable {
        /// Converged: the tip within this of the path on \[0, T\] \[m\].
        tracking: f64,
        /// Stalled: an accepted step lowering the cost by less than this, relative.
        stall: f64,
        /// The self-check (tip difference at [`REFINE`]× the substeps) above this \[m\]
        /// doubles the substeps and continues from the forces found (while the tip stays
        /// within 100 `tracking` tolerances of the path), …
        self_check: f64,
        /// … up to this many substeps.
        max_substeps: usize,
    },
}

/// Solves the whole-horizon problem on `model` along `trajectory`. `progress(k, cost)` after
/// each iteration k.
pub fn solve(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    progress: &mut dyn FnMut(usize, f64),
) -> HorizonOutcome {
    solve_mode(model, trajectory, settings, Mode::Horizon, progress)
}

/// [`solve`] in a [`Mode`].
pub fn solve_mode(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    mode: Mode,
    progress: &mut dyn FnMut(usize, f64),
) -> HorizonOutcome {
    let mut out = HorizonOutcome {
        inverse: InverseOutcome::empty(),
        iterations: 0,
        coarse_iterations: 0,
        costs: vec![],
        stop: Stop::Failed,
        pre: vec![],
        refined_difference: None,
        rollouts: 0,
        coarse_transfer: None,
        substeps: settings.substeps,
    };
    let (mut problem, rows, first, n_pre) = match Problem::set_up(model, trajectory, &settings) {
        Ok(s) => match mode {
            Mode::Horizon => (s.problem, s.rigid, s.n_pre, s.n_pre),
            Mode::Stable { .. } => {
                let mut all = s.back;
                let first = s.n_pre - all.len();
                all.extend(s.rigid);
                all.extend(s.ahead);
                (s.problem, all, first, s.n_pre)
            }
        },
        Err(e) => {
            out.inverse.failure = Some(e);
            return out;
        }
    };
    let m = settings.steps;
    let p = problem.unknowns();
    let mut stepper = GeneralizedAlpha::new(settings.rho_inf);
    let coefficients = stepper.coefficients();
    let mut forces = problem.reference.clone();
    let fine_k = problem.substeps;
    if let Mode::Stable { tracking, .. } = mode {
        problem.tracking = Some((tracking, n_pre, n_pre + m));
    }
    let (phases, windows) = match mode {
        Mode::Horizon => (phase_substeps(fine_k), settings.continuation),
        Mode::Stable { .. } => {
            // The open loop of the rigid forces over the whole extended grid can fail where
            // nothing restores a drift (PP, both joints free translations, with the aligned
            // hub's configurational force: d2 passes L2 in the post-window): then the growing
            // prefixes are solved first, each from the last, as the horizon's continuation.
            let mut probe = GeneralizedAlpha::new(settings.rho_inf);
            let (_, fail) = problem.open_loop(&mut probe, &forces, fine_k, false);
            out.rollouts += 1;
            let windows = if fail.is_some() {
                STABLE_CONTINUATION
            } else {
                1
            };
            (vec![fine_k], windows)
        }
    };
    let mut run = Run {
        states: vec![],
        forces: vec![],
        calls: vec![],
        clamped: vec![],
    };
    // Continuation: the growing prefixes of the horizon at the coarse substeps, each started
    // from the previous one's forces (see the module docs).
    let coarse_k = phases[0];
    for w in continuation_windows(m, windows) {
        let sub = problem.prefix(n_pre + w, coarse_k);
        let mut head = forces[..sub.unknowns()].to_vec();
        let lm = sub.levenberg_marquardt(
            &mut stepper,
            &mut head,
            COARSE_TOLERANCE,
            settings.max_iterations,
            coefficients,
            &mut out,
            progress,
        );
        out.coarse_iterations += lm.iterations;
        if lm.failure.is_some() {
            // A prefix the simulator cannot integrate: keep the forces that it can.
            continue;
        }
        let last = head.len() - 1;
        let shift = [
            head[last][0] - forces[last][0],
            head[last][1] - forces[last][1],
        ];
        forces[..head.len()].copy_from_slice(&head);
        for f in &mut forces[head.len()..] {
            f[0] += shift[0];
            f[1] += shift[1];
        }
    }
    let mut coarse_end = None;
    for (phase, &k) in phases.iter().enumerate() {
        let last = phase + 1 == phases.len();
        problem.substeps = k;
        let tolerance = match (mode, last) {
            (Mode::Stable { stall, .. }, _) => stall,
            (Mode::Horizon, true) => COST_TOLERANCE,
            (Mode::Horizon, false) => COARSE_TOLERANCE,
        };
        let lm = problem.levenberg_marquardt(
            &mut stepper,
            &mut forces,
            tolerance,
            settings.max_iterations,
            coefficients,
            &mut out,
            progress,
        );
        if last {
            if let Some(c) = coarse_end {
                out.coarse_transfer = out.costs.first().map(|&f| (c, f));
            }
        } else {
            out.coarse_iterations += lm.iterations;
            coarse_end = out.costs.last().copied();
        }
        run = lm.run;
        if let Some(e) = lm.failure {
            out.stop = Stop::Failed;
            out.inverse.failure = Some(e.into());
            finish(&mut out, p, model, trajectory, &rows, &run, &forces, first);
            return out;
        }
    }
    // Self-check: the same forces with the substeps refined; in the stable mode, while it
    // exceeds its bound, the solve again at twice the substeps from the forces found.
    let mut k = problem.substeps;
    loop {
        let mut fine = GeneralizedAlpha::new(settings.rho_inf);
        let (refined, fail) = problem.open_loop(&mut fine, &forces, k * REFINE, false);
        out.rollouts += 1;
        out.refined_difference = fail.is_none().then(|| {
            (first..first + rows.len())
                .map(|i| {
                    let a = model.tip(&run.states[i].q);
                    let b = model.tip(&refined.states[i].q);
                    (a[0] - b[0]).hypot(a[1] - b[1])
                })
                .fold(0.0, f64::max)
        });
        let Mode::Stable {
            self_check,
            max_substeps,
            stall,
            ..
        } = mode
        else {
            break;
        };
        let within = out.refined_difference.is_some_and(|d| d <= self_check);
        // A run far from the path (beyond 100 tracking tolerances) is not refined: finer
        // substeps cannot make it an answer, and each doubling costs as much as all before.
        let (tol, a, b) = problem.tracking.unwrap_or((f64::INFINITY, 0, 0));
        let useful = problem.tracking_error(&run, a, b) <= 100.0 * tol;
        if within || !useful || 2 * k > max_substeps {
            break;
        }
        k *= 2;
        problem.substeps = k;
        let lm = problem.levenberg_marquardt(
            &mut stepper,
            &mut forces,
            stall,
            settings.max_iterations,
            coefficients,
            &mut out,
            progress,
        );
        run = lm.run;
        if let Some(e) = lm.failure {
            out.stop = Stop::Failed;
            out.inverse.failure = Some(e.into());
            break;
        }
    }
    out.substeps = problem.substeps;
    if mode == Mode::Horizon {
        out.pre = (0..n_pre)
            .map(|j| (problem.times[j + 1], forces[j]))
            .collect();
    }
    finish(&mut out, p, model, trajectory, &rows, &run, &forces, first);
    out
}

/// The wall time \[s\] of one open-loop run of `forces` (all the held forces of the problem of
/// `settings`, windows included) at the settings' substeps, the set-up not counted: the cost
/// unit of a solve. `None` if the problem cannot be set up or the run fails.
pub fn replay_wall(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    forces: &[[f64; 2]],
) -> Option<f64> {
    let setup = Problem::set_up(model, trajectory, &settings).ok()?;
    if forces.len() != setup.problem.unknowns() {
        return None;
    }
    let mut stepper = GeneralizedAlpha::new(settings.rho_inf);
    let clock = std::time::Instant::now();
    let (_, fail) = setup
        .problem
        .open_loop(&mut stepper, forces, setup.problem.substeps, false);
    let wall = clock.elapsed().as_secs_f64();
    fail.is_none().then_some(wall)
}

/// Fills the outcome's rows (SPEC §4) and forward-integration count from the run it ends
/// with: `rigid[i]` is the rigid motion at the run's grid index `first + i`, row 0 carries its
/// rigid force, row i > 0 the force held before it.
#[allow(clippy::too_many_arguments)]
fn finish(
    out: &mut HorizonOutcome,
    p: usize,
    model: &Model,
    trajectory: &Trajectory,
    rigid: &[RigidRow],
    run: &Run,
    forces: &[[f64; 2]],
    first: usize,
) {
    out.inverse.forward_integrations = out.rollouts * p;
    for s in run
        .states
        .iter()
        .chain(run.calls.iter().flatten().map(|c| &c.output))
    {
        out.inverse.note_rate(model, s);
    }
    let (iterations, integrations) = (out.iterations, out.rollouts);
    out.inverse.rows = rigid
        .iter()
        .enumerate()
        .map_while(|(i, r)| {
            let s = run.states.get(first + i)?;
            Some(if i == 0 {
                row(model, s, r, r.f, trajectory, 0, 0)
            } else {
                let f = forces[first + i - 1];
                row(model, s, r, f, trajectory, iterations, integrations)
            })
        })
        .collect();
}
