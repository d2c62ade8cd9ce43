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
//! fixed-start problem stops at its cap (measured in docs/stable.md).
//!
//! # Method
//! First the simultaneous solve (`shooting.rs`, `newton.rs`): direct multiple shooting on the
//! grid, the states at every grid time and the held forces the unknowns, the defects of the
//! replay's own generalized-α intervals as constraints, Gauss–Newton steps (exact
//! linearization of every substep, hub events included; the Riccati recursion with the
//! defects as affine terms) damped by Marquardt's μ on forces and states, from the rigid
//! motion along the extended path, undeformed, with the rigid forces; the intervals shot on
//! all cores. Converged when the replay of the forces from the start (the run `simulate
//! --forces` repeats) keeps the tip within [`TRACKING_TOLERANCE`]·(L1 + L2) of the path on
//! \[0, T\]; stalled when a step lowers the merit by less than [`TOLERANCE`], or by less than
//! half while the tip is more than [`NEAR`] tolerances off (the rigid start outside the
//! linearization's reach); at most [`NEWTON_CAP`] iterations a substep level.
//!
//! Where it does not converge, the single-shooting iteration of [`super::horizon`] with the
//! stable inverse's stopping rule: Levenberg–Marquardt steps from the rigid forces, each the
//! minimizer of the linearized cost by the same Riccati recursion, tried as a closed-loop run
//! (iLQR) on the real simulator; the answer that tracks the path more closely is kept, and the
//! summary's `stable.method` names it (`newton` or `levenberg-marquardt`).
//!
//! Either way, while the self-check (the forces at twice the substeps) exceeds
//! [`SELF_CHECK_TARGET`], the solve goes on from its forces at twice the substeps (up to
//! [`MAX_SUBSTEP_FACTOR`]×).
//!
//! # Windows
//! T_pre and T_post come from [`windows()`] unless the scene sets them (`solver.pre_actuation`,
//! `solver.post_actuation`).
//!
//! # Files
//! The settings and their defaults are in `settings.rs`, the windows' sizing in `windows.rs`,
//! the multiple-shooting point (its shots, defects, merit, linearization and step) in
//! `shooting.rs`, its Newton iteration in `newton.rs`, and [`solve()`], which runs the Newton
//! solve and the single-shooting fallback on the shared problem of [`super::horizon`], in
//! `solve.rs`.

mod newton;
mod settings;
mod shooting;
mod solve;
mod windows;

pub use newton::{FAR_DECREASE, NEAR, NEWTON_CAP, NEWTON_DAMPING};
pub use settings::{
    CONTINUATION, DEFAULT_LAMBDA, DEFAULT_MAX_ITERATIONS, MAX_SUBSTEP, MAX_SUBSTEP_FACTOR, Params,
    SELF_CHECK_TARGET, Settings, TOLERANCE, TRACKING_TOLERANCE, WINDOW_WEIGHTS, default_substeps,
    iteration_bound,
};
pub use shooting::DEFECT_TIME;
pub use solve::{Method, StableOutcome, solve};
pub use windows::{Sizing, WINDOW_QUANTILE, Windows, ZERO_SAMPLING, windows};
