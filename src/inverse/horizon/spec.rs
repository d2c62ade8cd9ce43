//! The definition of the least-squares problem that both the whole-horizon inverse
//! ([`super`]) and the stable inverse ([`crate::inverse::stable`]) solve: the grid and its
//! windows, where the arm starts, the penalty's reference and weight, and the weights of the
//! tip residuals in the windows. [`super::setup`] builds the problem from it.

use crate::robot::Branch;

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
    /// (docs/integration-step.md, "Why the optimizer needs a finer step"): the rigid
    /// reference's solution on C_PR replays far off at doubled substeps.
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
    /// pre-actuation from the path meets the tracking target, while from rest the arm swings
    /// wildly before t = 0 (docs/horizon.md, "Pre-actuation").
    pub const DEFAULT: PreStart = PreStart::Path;
    /// Every start with its name in `solver.pre_actuation_start`.
    pub const NAMED: &'static [(&'static str, PreStart)] =
        &[("rest", PreStart::Rest), ("path", PreStart::Path)];
}

/// The problem's definition ([`super::setup`] sets it up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Spec {
    /// T \[s\].
    pub(crate) duration: f64,
    /// m.
    pub(crate) steps: usize,
    /// IK branch.
    pub(crate) branch: Branch,
    /// Generalized-α substeps per grid step.
    pub(crate) substeps: usize,
    /// λ \[1\].
    pub(crate) lambda: f64,
    /// The force penalty's reference.
    pub(crate) regularization: Regularization,
    /// T_pre \[s\], ≥ 0 (rounded up to whole grid steps).
    pub(crate) pre_actuation: f64,
    /// Where a pre-actuated solve starts.
    pub(crate) pre_start: PreStart,
    /// T_post \[s\], ≥ 0 (rounded up to whole grid steps): held forces after t = T.
    pub(crate) post_actuation: f64,
    /// The weights of the tip residuals in the windows before 0 and after T against the path
    /// continued (0: the tip is not measured there).
    pub(crate) window_weights: [f64; 2],
}
