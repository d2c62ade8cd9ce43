//! The whole-horizon least-squares inverse (`flexlink inverse --solver horizon`), and the
//! machinery the stable inverse ([`crate::inverse::stable`]) shares with it: the problem, its
//! linearization, the Levenberg–Marquardt iteration, the continuation and the self-check.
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
//! phase's does, so an iteration costs well over a quarter of a final one (measured in
//! docs/horizon.md); it ends at a relative decrease below [`COARSE_TOLERANCE`], when stalled,
//! or at the cap), then from its forces at the full K (the stopping rule above). The cap
//! applies to each phase.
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
//! The settings and their defaults are in `settings.rs`, the outcome in `outcome.rs` and
//! [`solve`], which runs the phases, in `solve.rs`. The parts the stable inverse shares: the
//! problem's definition (`spec.rs`: the windows, the start, the penalty), its set-up
//! (`setup.rs`), the problem itself (its data, forward runs, residuals, linearization about a
//! run and self-check; `problem.rs`), the iteration (`levenberg_marquardt.rs`, its stopping
//! rule a parameter), the continuation (`continuation.rs`), the one-step maps in [`linearize`]
//! and the Gauss–Newton subproblem's recursion in [`riccati`].

pub(crate) mod continuation;
pub(crate) mod levenberg_marquardt;
pub mod linearize;
pub(crate) mod outcome;
pub(crate) mod problem;
pub mod riccati;
pub(crate) mod settings;
pub(crate) mod setup;
mod solve;
pub(crate) mod spec;

pub use continuation::continuation_windows;
pub use levenberg_marquardt::{MU_INITIAL, MU_MAX, MU_MIN};
pub use linearize::{LINEARIZATION_INTERVAL, refresh_substeps};
pub use outcome::{HorizonOutcome, Stop};
pub use settings::{
    COARSE_TOLERANCE, COARSEN, COST_TOLERANCE, DEFAULT_CONTINUATION, DEFAULT_LAMBDA,
    DEFAULT_MAX_ITERATIONS, MAX_SUBSTEP, Params, Settings, default_substeps, substeps_within,
};
pub use solve::{iteration_bound, phase_substeps, solve};
pub use spec::{PreStart, Regularization};

/// The self-check's refinement of the substeps and its warning threshold, shared with the
/// paper's algorithm ([`super::replay`]).
pub use super::replay::{REFINE, SELF_CHECK_WARNING};
