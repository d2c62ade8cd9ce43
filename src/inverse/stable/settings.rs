//! The settings of the stable inverse ([`super`]) and their defaults.

use crate::inverse::horizon::settings::substeps_within;
use crate::inverse::horizon::spec::{PreStart, Regularization, Spec};
use crate::robot::Branch;
use crate::time_grid::TimeGrid;
use crate::validate::{Invalid, require};

/// Default λ of the force-increment penalty (`solver.stable_lambda`): 1e-7, small enough that
/// the penalty's trade-off leaves the tip near the tracking tolerance, large enough to keep
/// the forces from chattering at the grid frequency. Smaller values help some scenes (C_RP)
/// and hurt others (PP); no smaller λ helps both (measured in docs/stable.md, "Why λ = 1e-7").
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
/// tracking there turns the problem into a large-residual one that stalls far from the
/// tracking tolerance on C_PR (measured in docs/stable.md, "Why the tip is free before 0").
pub const WINDOW_WEIGHTS: [f64; 2] = [0.0, 1.0];
/// The largest substep of the stable solver's own integration \[s\]: 0.5 ms, 20 substeps on
/// the 10 ms grids of Table 2. On C_PR the self-check (twice the substeps) exceeds the
/// 0.05 mm asked at 1 ms and stays below it at 0.5 ms (measured in docs/stable.md).
pub const MAX_SUBSTEP: f64 = 5e-4;
/// Default iteration cap per substep level (`solver.stable_max_iterations`): 60.
pub const DEFAULT_MAX_ITERATIONS: usize = 60;
/// Continuation windows of the stable inverse when the open loop of the rigid forces fails
/// (its prefixes \[−T_pre, j·T/W\], j = 1…W − 1, solved first).
pub const CONTINUATION: usize = 4;

/// The default substeps per grid step Δt \[s\]: the larger of `automatic` (the forward
/// simulator's choice, or the scene's `solver.substeps`) and ⌈Δt / [`MAX_SUBSTEP`]⌉.
pub fn default_substeps(automatic: usize, dt: f64) -> usize {
    substeps_within(automatic, dt, MAX_SUBSTEP)
}

/// The most iterations [`super::solve()`] can make (its progress counts up to this): the
/// Newton solve's cap and the fallback's, at the initial substeps and at each doubling up to
/// [`MAX_SUBSTEP_FACTOR`].
pub fn iteration_bound(settings: &Settings) -> usize {
    let doublings = MAX_SUBSTEP_FACTOR.max(1).ilog2() as usize;
    let newton = settings.max_iterations.min(super::newton::NEWTON_CAP);
    (settings.max_iterations + newton) * (1 + doublings)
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
    /// T_pre \[s\]; `None`: from the zeros ([`super::windows()`]).
    pub pre_actuation: Option<f64>,
    /// T_post \[s\]; `None`: from the zeros.
    pub post_actuation: Option<f64>,
    /// The relative cost decrease below which the iteration has stalled ([`TOLERANCE`]).
    pub tolerance: f64,
    /// The tip residuals' weights in the windows ([`WINDOW_WEIGHTS`]).
    pub window_weights: [f64; 2],
}

impl Settings {
    /// The problem these settings define with the windows `actuation` = \[T_pre, T_post\]
    /// \[s\]: the smooth reference, the arm started on the path continued back.
    pub(crate) fn spec(&self, actuation: [f64; 2]) -> Spec {
        Spec {
            duration: self.duration,
            steps: self.steps,
            branch: self.branch,
            substeps: self.substeps,
            lambda: self.lambda,
            regularization: Regularization::Smooth,
            pre_actuation: actuation[0],
            pre_start: PreStart::Path,
            post_actuation: actuation[1],
            window_weights: self.window_weights,
        }
    }
}

/// `solver.pre_actuation`, `post_actuation`, `stable_*`: the stable inverse's settings as a scene
/// gives them, each absent key at its default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Params {
    /// T_pre \[s\], ≥ 0; absent: from the zeros
    pub pre_actuation: Option<f64>,
    /// T_post \[s\], ≥ 0; absent: from the zeros
    pub post_actuation: Option<f64>,
    /// Generalized-α substeps per grid step, 1 ≤ substeps ≤ 10⁵; absent: [`default_substeps`]
    /// of the forward run's choice
    pub substeps: Option<usize>,
    /// λ of the force-increment penalty \[1\], ≥ 0; default [`DEFAULT_LAMBDA`]
    pub lambda: f64,
    /// Iteration cap, 1 ≤ cap ≤ 10⁵; default [`DEFAULT_MAX_ITERATIONS`]
    pub max_iterations: usize,
}

impl Default for Params {
    fn default() -> Params {
        Params {
            pre_actuation: None,
            post_actuation: None,
            substeps: None,
            lambda: DEFAULT_LAMBDA,
            max_iterations: DEFAULT_MAX_ITERATIONS,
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
        let window = |t: Option<f64>| t.is_none_or(|t| t >= 0.0 && t.is_finite());
        require(window(self.pre_actuation), "solver.pre_actuation", "≥ 0")?;
        require(window(self.post_actuation), "solver.post_actuation", "≥ 0")?;
        require(
            self.substeps.is_none_or(|k| cap.contains(&k)),
            "solver.stable_substeps",
            "an integer in [1, 100000]",
        )?;
        require(
            self.lambda >= 0.0 && self.lambda.is_finite(),
            "solver.stable_lambda",
            "≥ 0",
        )?;
        require(
            cap.contains(&self.max_iterations),
            "solver.stable_max_iterations",
            "an integer in [1, 100000]",
        )
    }
}

impl Settings {
    /// The stable inverse's settings on `grid` for IK branch `branch`, generalized-α's ρ∞
    /// `rho_inf` and the scene's `params`: the substeps `params.substeps`, else
    /// [`default_substeps`] of the forward simulator's choice `automatic`; the stall
    /// tolerance [`TOLERANCE`] and the windows' weights [`WINDOW_WEIGHTS`].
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
            max_iterations: params.max_iterations,
            pre_actuation: params.pre_actuation,
            post_actuation: params.post_actuation,
            tolerance: TOLERANCE,
            window_weights: WINDOW_WEIGHTS,
        }
    }
}
