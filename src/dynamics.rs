//! The equations of motion as a residual (paper eq. 2), for the forward integrators.
//!
//! r(Q, Q̇, Q̈) = M(Q)·Q̈ + C(Q,Q̇)·Q̇ + D(Q)·Q̇ + K·Q − G(Q) − F, F = \[f1, f2, 0, …, 0\],
//! D = α·M + β·K (eq. 4; α·M on the elastic block only when `damping.joints = false`).
//! Products use M's sparsity pattern (joint rows and columns, and the band of the elastic
//! block), so a residual costs O(n). Generic in the scalar: num-dual differentiates the
//! residual itself for the implicit integrator's Newton matrix.

use crate::ad::Real;
use crate::model::Model;
use crate::model::mass::Evaluation;
use nalgebra::{DMatrix, DVector};

impl Model {
    /// r(Q, Q̇, Q̈) for joint forces `f` \[N or N·m\], all 2n+4 rows, into `res`; `work` is
    /// scratch from [`Evaluation::zeros`].
    pub fn residual_into<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        acc: &[T],
        f: [T; 2],
        work: &mut Evaluation<T>,
        res: &mut DVector<T>,
    ) {
        self.evaluate_into(q, v, work);
        let (alpha, beta, joints) = self
            .damping
            .map_or((0.0, 0.0, true), |d| (d.alpha, d.beta, d.joints));
        for i in 0..res.len() {
            res[i] = work.coriolis[i] - work.gravity[i];
        }
        res[0] -= f[0];
        res[1] -= f[1];
        let m = &work.mass;
        let k = &self.stiffness;
        self.for_each_entry(res.len(), |i, c| {
            let a = if joints || (i >= 2 && c >= 2) {
                alpha
            } else {
                0.0
            };
            let kic = k[(i, c)];
            res[i] += m[(i, c)] * (acc[c] + v[c] * a) + (v[c] * beta + q[c]) * kic;
        });
    }

    /// Total energy E = T + P \[J\]: ½Q̇ᵀM Q̇ plus the elastic and gravity potentials.
    pub fn total_energy(&self, q: &[f64], v: &[f64]) -> f64 {
        self.energy_and_damping_power(q, v).0
    }

    /// Power dissipated by damping, Q̇ᵀ D Q̇ \[W\].
    pub fn damping_power(&self, q: &[f64], v: &[f64]) -> f64 {
        self.energy_and_damping_power(q, v).1
    }

    /// (E, Q̇ᵀDQ̇) \[J, W\] from one evaluation of M, by pattern products (O(n)).
    pub fn energy_and_damping_power(&self, q: &[f64], v: &[f64]) -> (f64, f64) {
        let m = self.mass_matrix(q);
        let (alpha, beta, joints) = self
            .damping
            .map_or((0.0, 0.0, true), |d| (d.alpha, d.beta, d.joints));
        let (mut t2, mut ue2, mut pd) = (0.0, 0.0, 0.0);
        let k = &self.stiffness;
        self.for_each_entry(q.len(), |i, c| {
            let mv = m[(i, c)] * v[i] * v[c];
            t2 += mv;
            ue2 += k[(i, c)] * q[i] * q[c];
            let a = if joints || (i >= 2 && c >= 2) {
                alpha
            } else {
                0.0
            };
            pd += a * mv + beta * k[(i, c)] * v[i] * v[c];
        });
        (0.5 * (t2 + ue2) + self.gravity_potential(q), pd)
    }

    /// The accelerations of the `free` coordinates that satisfy the equations of motion on
    /// their rows, given Q, Q̇ and the accelerations already in `acc` for every other coordinate
    /// (prescribed or clamped). Returns `None` if M restricted to `free` is singular.
    pub fn solve_accelerations(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &mut [f64],
        f: [f64; 2],
        free: &[usize],
    ) -> Option<()> {
        let n = self.dofs();
        let mut work = Evaluation::zeros(n);
        let mut res = DVector::zeros(n);
        for &i in free {
            acc[i] = 0.0;
        }
        self.residual_into(q, v, acc, f, &mut work, &mut res);
        let mff = DMatrix::from_fn(free.len(), free.len(), |r, c| work.mass[(free[r], free[c])]);
        let rhs = DVector::from_fn(free.len(), |r, _| -res[free[r]]);
        let sol = mff.cholesky()?.solve(&rhs);
        for (r, &i) in free.iter().enumerate() {
            acc[i] = sol[r];
        }
        Some(())
    }
}
