//! Reference M and C·Q̇: the literal num-dual derivatives of the kinetic energy.
//!
//! - M_ab = ∂²T/∂Q̇_a∂Q̇_b by hyper-dual numbers (exact second derivatives);
//! - C·Q̇ = Ṁ·Q̇ − ½∂(Q̇ᵀMQ̇)/∂Q (paper eq. 3), with (Ṁ·Q̇)_a = Σ_k ∂²T/∂Q̇_a∂Q_k·Q̇_k (a
//!   hyper-dual number along e_a in Q̇ and along Q̇ in Q) and ½∂(Q̇ᵀMQ̇)/∂Q = ∂T/∂Q (a dual
//!   number per coordinate).
//!
//! O(n²) energy evaluations for M and O(n) for C·Q̇: slow, for cross-checking
//! [`super::mass`], never for time stepping.

use super::Model;
use crate::energy::{REFERENCE_POINTS, kinetic_energy};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, HyperDual64};

impl Model {
    /// M(Q) as the num-dual Hessian ∂²T/∂Q̇² of the directly evaluated kinetic energy.
    pub fn mass_matrix_reference(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.dofs();
        let qh: Vec<HyperDual64> = q.iter().map(|&x| HyperDual64::from(x)).collect();
        let mut m = DMatrix::zeros(n, n);
        for a in 0..n {
            for b in a..n {
                let qd: Vec<HyperDual64> = (0..n)
                    .map(|k| {
                        HyperDual64::new(
                            0.0,
                            if k == a { 1.0 } else { 0.0 },
                            if k == b { 1.0 } else { 0.0 },
                            0.0,
                        )
                    })
                    .collect();
                let t = kinetic_energy(self, &qh, &qd, REFERENCE_POINTS);
                m[(a, b)] = t.eps1eps2;
                m[(b, a)] = t.eps1eps2;
            }
        }
        m
    }

    /// C(Q,Q̇)·Q̇ by the literal eq. 3 on num-dual derivatives of T.
    pub fn coriolis_reference(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let n = self.dofs();
        let mut out = DVector::zeros(n);
        for a in 0..n {
            // (Ṁ Q̇)_a: eps1 moves Q̇ along e_a, eps2 moves Q along Q̇.
            let qh: Vec<HyperDual64> = (0..n)
                .map(|k| HyperDual64::new(q[k], 0.0, qd[k], 0.0))
                .collect();
            let qdh: Vec<HyperDual64> = (0..n)
                .map(|k| HyperDual64::new(qd[k], if k == a { 1.0 } else { 0.0 }, 0.0, 0.0))
                .collect();
            let mdot_qd = kinetic_energy(self, &qh, &qdh, REFERENCE_POINTS).eps1eps2;
            // ∂T/∂Q_a = ½ ∂(Q̇ᵀMQ̇)/∂Q_a.
            let qa: Vec<Dual64> = (0..n)
                .map(|k| Dual64::new(q[k], if k == a { 1.0 } else { 0.0 }))
                .collect();
            let qda: Vec<Dual64> = qd.iter().map(|&x| Dual64::from(x)).collect();
            let dt_dq = kinetic_energy(self, &qa, &qda, REFERENCE_POINTS).eps;
            out[a] = mdot_qd - dt_dq;
        }
        out
    }
}
