//! Where the link-2 model is chosen for the equations of motion: the residual r(Q, Q̇, Q̈), its
//! Jacobian and tangent, and the energy bookkeeping dispatch here on the model's link-2 model
//! (the quantities they are built from dispatch in [`crate::model::link2`]): the paper's node
//! clamp ([`super`], [`super::tangent`]) or the hub-aligned moving domain
//! ([`crate::model::aligned`]).

use super::JacobianWeights;
use super::tangent::Tangent;
use crate::ad::Real;
use crate::model::mass::Evaluation;
use crate::model::system::{Link2Model, Model};
use nalgebra::{DMatrix, DVector};

impl Model {
    /// r(Q, Q̇, Q̈) for joint forces `f` \[N or N·m\], all 2n+4 rows, into `res`, element by
    /// element without forming M (with geometric stiffening too). `work`, scratch from
    /// [`Evaluation::zeros`], is not written (call [`Model::evaluate_into`] for M, C·Q̇, G); it
    /// stays in the signature for the callers that hold one.
    pub fn residual_into<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        acc: &[T],
        f: [T; 2],
        work: &mut Evaluation<T>,
        res: &mut DVector<T>,
    ) {
        let _ = work;
        let damping = self.damping_terms();
        match &self.link2 {
            Link2Model::Aligned(_) => self.aligned_residual(q, v, acc, f, damping, res),
            Link2Model::NodeClamp => self.residual_by_elements(q, v, acc, f, damping, res),
        }
    }

    /// S = w_q·∂r/∂Q + w_v·∂r/∂Q̇ + w_a·∂r/∂Q̈ at (`q`, `v`, `acc`), all 2n+4 rows and columns,
    /// into `out` (entries outside M's pattern are left untouched; `out` starts zeroed and is
    /// only ever filled here). The joint forces do not depend on the state, so they drop out.
    ///
    /// Without geometric stiffening, from the one-pass tangent ([`crate::dynamics::tangent`]: M, R_Q, R_V element
    /// by element from second- and third-order num-dual kinematics); with stiffening (M dense
    /// through the foreshortening), one num-dual residual per column.
    pub fn residual_jacobian(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        w: JacobianWeights,
        out: &mut DMatrix<f64>,
    ) {
        match &self.link2 {
            Link2Model::Aligned(_) => {
                let d = self.damping_terms();
                self.aligned_jacobian(q, v, acc, (w.q, w.v, w.a), d, out)
            }
            Link2Model::NodeClamp => self.clamped_residual_jacobian(q, v, acc, w, out),
        }
    }

    /// (E, Q̇ᵀDQ̇) \[J, W\]: T and its joint-free part from [`Model::kinetic_energies`]
    /// (Q̇ᵀα·MQ̇ = 2α·T, or 2α·T_e with `damping.joints = false`), the elastic terms by pattern
    /// products with K (O(n)), and the gravity potential.
    pub fn energy_and_damping_power(&self, q: &[f64], v: &[f64]) -> (f64, f64) {
        match &self.link2 {
            Link2Model::Aligned(_) => {
                let (alpha, beta, joints) = self.damping_terms();
                let [t, te, qkq, vkv] = self.aligned_energies(q, v);
                let damped = if joints { t } else { te };
                (
                    t + 0.5 * qkq + self.gravity_potential(q),
                    2.0 * alpha * damped + beta * vkv,
                )
            }
            Link2Model::NodeClamp => self.clamped_energy_and_damping_power(q, v),
        }
    }

    /// (M, R_Q, R_V) of the residual at (`q`, `v`, `acc`) into `out` (see the module docs; the
    /// joint forces do not depend on the state and drop out).
    pub fn residual_tangent(&self, q: &[f64], v: &[f64], acc: &[f64], out: &mut Tangent) {
        match &self.link2 {
            Link2Model::Aligned(_) => {
                // element by element, from dual vectors over each element's local coordinates
                let d = self.damping_terms();
                self.aligned_jacobian(q, v, acc, (1.0, 0.0, 0.0), d, &mut out.rq);
                self.aligned_jacobian(q, v, acc, (0.0, 1.0, 0.0), d, &mut out.rv);
                self.aligned_jacobian(q, v, acc, (0.0, 0.0, 1.0), d, &mut out.mass);
            }
            Link2Model::NodeClamp => self.clamped_residual_tangent(q, v, acc, out),
        }
    }
}
