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
//! The iteration of [`super::horizon`] with the stable inverse's own loop and stopping rule
//! (`solve.rs`): Levenberg–Marquardt steps from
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
//! T_pre and T_post come from [`windows()`] unless the scene sets them (`solver.pre_actuation`,
//! `solver.post_actuation`).
//!
//! # Files
//! The settings and their defaults are in `settings.rs`, the windows' sizing in `windows.rs`,
//! and [`solve()`], the stable inverse's loop on the shared problem and iteration of
//! [`super::horizon`], in `solve.rs`.

mod settings;
mod solve;
mod windows;

pub use settings::{
    CONTINUATION, DEFAULT_LAMBDA, DEFAULT_MAX_ITERATIONS, MAX_SUBSTEP, MAX_SUBSTEP_FACTOR, Params,
    SELF_CHECK_TARGET, Settings, TOLERANCE, TRACKING_TOLERANCE, WINDOW_WEIGHTS, default_substeps,
    iteration_bound,
};
pub use solve::{StableOutcome, solve};
pub use windows::{Sizing, WINDOW_QUANTILE, Windows, ZERO_SAMPLING, windows};
