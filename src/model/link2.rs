//! Where the link-2 model is chosen for the model's own quantities: every one whose form
//! depends on how link 2 meets the hub (M and C·Q̇, T, K(d2), β-damping, gravity, the element
//! length) dispatches here on `Link2Model` — the paper's node clamp ([`super::mass`],
//! [`crate::boundary`]) or the hub-aligned moving domain ([`super::aligned`]). The equations of
//! motion built on them dispatch in [`crate::dynamics::link2`], the layer above. A new beam
//! model adds a variant and one arm per method in these two files.

use super::aligned::domain::Aligned;
use super::mass::Evaluation;
use super::system::{Link2Model, Model};
use crate::ad::Real;
use nalgebra::DMatrix;
use std::borrow::Cow;

impl Model {
    /// Whether link 2 is hub-aligned (a P joint 2 with `link2.hub = "aligned"` and n ≥ 1).
    pub fn hub_aligned(&self) -> bool {
        matches!(self.link2, Link2Model::Aligned(_))
    }

    /// d_min \[m\]: the shortest free length with elastic coordinates (hub-aligned only).
    pub fn min_free_length(&self) -> Option<f64> {
        match &self.link2 {
            Link2Model::Aligned(a) => Some(a.min_free),
            Link2Model::NodeClamp => None,
        }
    }

    /// The hub-aligned model's constants; called only on a hub-aligned model.
    pub(crate) fn aligned_data(&self) -> &Aligned {
        match &self.link2 {
            Link2Model::Aligned(a) => a,
            Link2Model::NodeClamp => unreachable!("called only on a hub-aligned model"),
        }
    }

    /// K at joint coordinate `q2` \[(2n+4)²\]: the constant [`Model::stiffness`], or K(d2) for the
    /// hub-aligned link 2, whose elements have length max(d2, d_min)/n.
    pub fn stiffness_at(&self, q2: f64) -> Cow<'_, DMatrix<f64>> {
        match &self.link2 {
            Link2Model::Aligned(_) => Cow::Owned(self.aligned_stiffness(q2)),
            Link2Model::NodeClamp => Cow::Borrowed(&self.stiffness),
        }
    }

    /// The element length \[m\] at joint coordinate `q2`: le, or max(d2, d_min)/n for the
    /// hub-aligned link 2.
    pub fn element_length_at(&self, q2: f64) -> f64 {
        match &self.link2 {
            Link2Model::Aligned(_) => self.covered_length(q2) / self.elements as f64,
            Link2Model::NodeClamp => self.element_length(),
        }
    }

    /// β·D_K \[(2n+4)²\]: the stiffness-proportional part of D at `q` (β \[s\]): β·K, or β·BᵀK(d2)B
    /// on the rates at fixed ξ for the hub-aligned link 2.
    pub(crate) fn beta_damping(&self, q: &[f64], beta: f64) -> DMatrix<f64> {
        match &self.link2 {
            Link2Model::Aligned(_) => self.aligned_beta_damping(q, beta),
            Link2Model::NodeClamp => &self.stiffness * beta,
        }
    }

    /// `p` \[J\] (link 1's gravity potential) plus link 2's and the payload's, for gravity `gv`
    /// \[m/s²\].
    pub(crate) fn link2_gravity_potential(&self, q: &[f64], gv: [f64; 2], p: f64) -> f64 {
        match &self.link2 {
            Link2Model::Aligned(_) => p + self.aligned_gravity_potential(q, gv),
            Link2Model::NodeClamp => self.clamped_gravity_potential(q, gv, p),
        }
    }

    /// M(Q), C·Q̇ and G at state (`q`, `qd`) of length [`Model::dofs`], into `out`.
    ///
    /// The caller checks the lengths ([`Model::check_state`]); clamped coordinates keep their
    /// rows and columns (the boundary conditions remove them later). `out` must come from
    /// [`Evaluation::zeros`] and only ever be filled here: entries outside M's sparsity pattern
    /// are left untouched (zero).
    pub fn evaluate_into<T: Real>(&self, q: &[T], qd: &[T], out: &mut Evaluation<T>) {
        match &self.link2 {
            Link2Model::Aligned(_) => self.evaluate_aligned_into(q, qd, out),
            Link2Model::NodeClamp => self.clamped_evaluate_into(q, qd, out),
        }
    }

    /// (T, T_e) \[J\]: the kinetic energy ½Σμ|ṙ|² at (`q`, `qd`) over the quadrature points of
    /// M, and the same with the joint rates set to zero (the part α·M damps when
    /// `damping.joints = false`). Velocities by the product rule on the frame's derivatives
    /// (`Frames`; link 1 by a dual vector along the two rate vectors): a small fraction of
    /// the cost of M, and ½Q̇ᵀMQ̇ = T to rounding (tested). For the energy bookkeeping of the
    /// forward runs.
    pub fn kinetic_energies(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        match &self.link2 {
            Link2Model::Aligned(_) => {
                let [t, te, _, _] = self.aligned_energies(q, qd);
                (t, te)
            }
            Link2Model::NodeClamp => self.clamped_kinetic_energies(q, qd),
        }
    }
}
