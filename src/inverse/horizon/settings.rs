//! The settings of the whole-horizon inverse ([`super`]) and their defaults.

use super::spec::{PreStart, Regularization, Spec};
use crate::robot::Branch;
use crate::time_grid::TimeGrid;
use crate::validate::{Invalid, require};

/// Default λ \[1\] (see the module docs): 1e-5 — with the default smooth reference, a force
/// increment of one RMS rigid force over one grid step costs as much as a tip error of
/// √λ ≈ 3.2e-3 reach (3.2 mm on the 1 m arms of Table 2). Chosen by the max tip error on
/// Table 2's scenes at 40 substeps; the fixed-start C_PR solve is sensitive to it and chaotic
/// in the rounding (measured in docs/horizon.md, "Sensitivity to λ from the fixed start").
pub const DEFAULT_LAMBDA: f64 = 1e-5;
/// The largest integration substep the default [`default_substeps`] allows \[s\]: 0.25 ms,
/// 40 substeps on the 10 ms grids of Table 2. Chosen from the convergence of the tip in the
/// substeps under the same forces on C_PR: the coarsest substep whose solved forces replay at
/// twice the substeps within the self-check's 1 mm ([`super::SELF_CHECK_WARNING`]; measured in
/// docs/integration-step.md).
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

/// The coarse phase integrates with ⌈K / this⌉ substeps (K the solver's, when K ≥ 2·this):
/// 4: rollouts four times cheaper, iterations less so (the linearization evaluates as many
/// tangents in both phases; module docs), and they do most of the descent.
pub const COARSEN: usize = 4;
/// The coarse phase ends when an accepted step lowers its cost by less than this (1e-4
/// relative); the final phase at the full substeps then corrects the forces for the finer
/// integration.
pub const COARSE_TOLERANCE: f64 = 1e-4;

/// Default continuation windows W (`solver.horizon_continuation`): 1, none. On C_PR W = 4 ends
/// far worse than none: each prefix's solution leaves the unstable link deformed at its end,
/// the extension then starts from a large cost, and Levenberg–Marquardt settles in a basin of
/// large deflections (docs/horizon.md, "What does not help, measured").
pub const DEFAULT_CONTINUATION: usize = 1;
/// Default iteration cap (per phase): 30.
pub const DEFAULT_MAX_ITERATIONS: usize = 30;
/// An accepted step that lowers the cost by less than this fraction (1e-6: the tip errors then
/// change by less than 5e-7 of themselves) ends the iteration as converged.
pub const COST_TOLERANCE: f64 = 1e-6;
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
    /// Iteration cap (per phase and per continuation window).
    pub max_iterations: usize,
    /// W, the continuation windows (`solver.horizon_continuation`, default
    /// [`DEFAULT_CONTINUATION`]): before the whole horizon, the prefixes
    /// \[0, j·T/W\], j = 1…W − 1, are solved in turn at the coarse substeps; 1 = none.
    pub continuation: usize,
}

impl Settings {
    /// The problem these settings define: the path alone after T (no post-actuation, the
    /// windows' tips not measured).
    pub(crate) fn spec(&self) -> Spec {
        Spec {
            duration: self.duration,
            steps: self.steps,
            branch: self.branch,
            substeps: self.substeps,
            lambda: self.lambda,
            regularization: self.regularization,
            pre_actuation: self.pre_actuation,
            pre_start: self.pre_start,
            post_actuation: 0.0,
            window_weights: [0.0; 2],
        }
    }
}

/// `solver.horizon_*`, `pre_actuation`, `pre_actuation_start`: the whole-horizon inverse's
/// settings as a scene gives them, each absent key at its default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Params {
    /// λ: weight of the force penalty \[1\], ≥ 0; default [`DEFAULT_LAMBDA`]
    pub lambda: f64,
    /// Levenberg–Marquardt iteration cap per phase, 1 ≤ cap ≤ 10⁵; default
    /// [`DEFAULT_MAX_ITERATIONS`]
    pub max_iterations: usize,
    /// Continuation windows W, 1 ≤ W ≤ 1000; default [`DEFAULT_CONTINUATION`]
    pub continuation: usize,
    /// Reference of the force penalty; default [`Regularization::DEFAULT`]
    pub regularization: Regularization,
    /// Generalized-α substeps per grid step of the solver's own integration, 1 ≤ substeps ≤
    /// 10⁵; absent: [`default_substeps`] of the forward run's choice
    pub substeps: Option<usize>,
    /// T_pre: time before t = 0 over which the joints are pre-actuated \[s\], ≥ 0; default 0
    pub pre_actuation: f64,
    /// Where a pre-actuated solve starts; default [`PreStart::DEFAULT`]
    pub pre_start: PreStart,
}

impl Default for Params {
    fn default() -> Params {
        Params {
            lambda: DEFAULT_LAMBDA,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            continuation: DEFAULT_CONTINUATION,
            regularization: Regularization::DEFAULT,
            substeps: None,
            pre_actuation: 0.0,
            pre_start: PreStart::DEFAULT,
        }
    }
}

impl Params {
    /// Checks every field against the range its key allows.
    ///
    /// # Errors
    /// [`Invalid`] naming the first key out of range.
    pub fn validate(&self) -> Result<(), Invalid> {
        let cap = 1..=100_000;
        require(
            self.lambda >= 0.0 && self.lambda.is_finite(),
            "solver.horizon_lambda",
            "≥ 0",
        )?;
        require(
            cap.contains(&self.max_iterations),
            "solver.horizon_max_iterations",
            "an integer in [1, 100000]",
        )?;
        require(
            (1..=1000).contains(&self.continuation),
            "solver.horizon_continuation",
            "an integer in [1, 1000]",
        )?;
        require(
            self.substeps.is_none_or(|k| cap.contains(&k)),
            "solver.horizon_substeps",
            "an integer in [1, 100000]",
        )?;
        require(
            self.pre_actuation >= 0.0 && self.pre_actuation.is_finite(),
            "solver.pre_actuation",
            "≥ 0",
        )
    }
}

impl Settings {
    /// The solver's settings on `grid` for IK branch `branch`, generalized-α's ρ∞ `rho_inf`
    /// and the scene's `params`: the substeps `params.substeps`, else [`default_substeps`] of
    /// the forward simulator's choice `automatic`.
    pub fn new(
        grid: TimeGrid,
        branch: Branch,
        rho_inf: f64,
        automatic: usize,
        params: &Params,
    ) -> Settings {
        Settings {
            duration: grid.duration,
            steps: grid.steps,
            branch,
            substeps: params
                .substeps
                .unwrap_or_else(|| default_substeps(automatic, grid.dt())),
            rho_inf,
            lambda: params.lambda,
            regularization: params.regularization,
            pre_actuation: params.pre_actuation,
            pre_start: params.pre_start,
            max_iterations: params.max_iterations,
            continuation: params.continuation,
        }
    }
}
