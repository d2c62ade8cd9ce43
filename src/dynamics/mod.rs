//! The equations of motion as a residual (paper eq. 2), for the forward integrators.
//!
//! r(Q, Q̇, Q̈) = M(Q)·Q̈ + C(Q,Q̇)·Q̇ + D(Q)·Q̇ + K·Q − G(Q) − F, F = \[f1, f2, 0, …, 0\],
//! D = α·M + β·K (eq. 4; α·M on the elastic block only when `damping.joints = false`).
//! Products use M's sparsity pattern (joint rows and columns, and the band of the elastic
//! block), so a residual costs O(n). Generic in the scalar (num-dual differentiates the
//! residual itself column by column, the independent route to its Jacobians); the Newton
//! matrix and the whole-horizon linearization use the one-pass tangent of [`tangent`].

pub mod link2;
pub mod tangent;

use crate::ad::Real;
use crate::model::Model;
use crate::model::mass::{Evaluation, for_each_in_pattern, mass_damping, stiffness_band};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual2, Dual64};

/// Weights (w_q, w_v, w_a) of the combination w_q·∂r/∂Q + w_v·∂r/∂Q̇ + w_a·∂r/∂Q̈ that
/// [`Model::residual_jacobian`] forms (the generalized-α iteration matrix is (β′, γ′, 1)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianWeights {
    /// w_q \[s²\] for the generalized-α matrix.
    pub q: f64,
    /// w_v \[s\].
    pub v: f64,
    /// w_a (dimensionless).
    pub a: f64,
}

impl Model {
    /// r from an evaluation `work` of M, C·Q̇ and G at (`q`, `v`) ([`Model::evaluate_into`]):
    /// the products with M's and K's patterns (the assembled form of eq. 2).
    fn assembled_residual<T: Real>(
        &self,
        work: &Evaluation<T>,
        q: &[T],
        v: &[T],
        acc: &[T],
        f: [T; 2],
        res: &mut DVector<T>,
    ) {
        let (alpha, beta, joints) = self.damping_terms();
        for i in 0..res.len() {
            res[i] = work.coriolis[i] - work.gravity[i];
        }
        res[0] -= f[0];
        res[1] -= f[1];
        let m = &work.mass;
        if self.hub_aligned() {
            self.for_each_entry(res.len(), |i, c| {
                let a = mass_damping(alpha, joints, i >= 2, c);
                res[i] += m[(i, c)] * (acc[c] + v[c] * a);
            });
            return self.add_aligned_elastic(q, v, beta, res);
        }
        let k = &self.stiffness;
        self.for_each_entry(res.len(), |i, c| {
            let a = mass_damping(alpha, joints, i >= 2, c);
            let kic = k[(i, c)];
            res[i] += m[(i, c)] * (acc[c] + v[c] * a) + (v[c] * beta + q[c]) * kic;
        });
    }

    /// (α, β, damping.joints) of the Rayleigh damping; (0, 0, true) without damping.
    pub(crate) fn damping_terms(&self) -> (f64, f64, bool) {
        self.damping
            .map_or((0.0, 0.0, true), |d| (d.alpha, d.beta, d.joints))
    }

    /// [`Model::residual_into`] without geometric stiffening, element by element: each
    /// element's contribution M_j·(Q̈ + α·Q̇) + (C·Q̇)_j − G_j as Σ μ·Jᵀ·(J·(Q̈ + α·Q̇) + a_c − g)
    /// over its points ([`Model::element_forces`], the points and kinematics of
    /// [`Model::evaluate_into`]) goes straight into its six rows, without forming M; then link 1, the forces and
    /// K·(Q + β·Q̇). Equal to the assembled form to rounding (`tests/model/`).
    pub(crate) fn residual_by_elements<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        acc: &[T],
        f: [T; 2],
        (alpha, beta, joints): (f64, f64, bool),
        res: &mut DVector<T>,
    ) {
        let n = res.len();
        let zero = T::from(0.0);
        res.fill(zero);
        let elastic = self.elements > 0;
        let frames = self.frames([q[0], q[1]], [v[0], v[1]]);
        let k = if elastic { 6 } else { 2 };
        if self.stiffening.is_some() {
            self.stiffened_element_rows(q, v, acc, (alpha, joints), res);
        }
        for j in 1..=self.elements.max(1) {
            if self.stiffening.is_some() {
                break;
            }
            let o = 2 * j;
            let idx = [0, 1, o, o + 1, o + 2, o + 3];
            let local = elastic.then(|| {
                (
                    std::array::from_fn(|c| q[o + c]),
                    std::array::from_fn(|c| v[o + c]),
                )
            });
            let la = std::array::from_fn(|c| if c < k { acc[idx[c]] } else { zero });
            let lv = std::array::from_fn(|c| if c < k { v[idx[c]] } else { zero });
            let e = self.element_forces(j, &frames, local, (&la, &lv, k), (alpha, joints));
            for r in 0..k {
                res[idx[r]] += e[r];
            }
        }
        let (m, c, g) = self.link1_terms(q[0], Dual2::new(q[0], v[0], zero));
        let a1 = mass_damping(alpha, joints, false, 0);
        res[0] += m * (acc[0] + v[0] * a1) + c - g;
        res[0] -= f[0];
        res[1] -= f[1];
        // K·(Q + β·Q̇) over K's band (symmetric: row i is column i)
        let ks = self.stiffness.as_slice();
        for i in 2..n {
            let col = &ks[i * n..(i + 1) * n];
            let mut r = zero;
            for c in stiffness_band(i, n) {
                r += (v[c] * beta + q[c]) * col[c];
            }
            res[i] += r;
        }
    }

    /// [`Model::residual_jacobian`] for the node-clamped link 2.
    pub(crate) fn clamped_residual_jacobian(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        w: JacobianWeights,
        out: &mut DMatrix<f64>,
    ) {
        if self.stiffening.is_some() {
            return self.residual_jacobian_by_columns(q, v, acc, w, out);
        }
        for_each_in_pattern(self.dofs(), |i, k| out[(i, k)] = 0.0);
        self.tangent_entries(q, v, acc, |i, c, m, rq, rv| {
            out[(i, c)] += w.a * m + w.q * rq + w.v * rv;
        });
    }

    /// [`Model::residual_jacobian`] one column at a time: a first-order num-dual residual per
    /// coordinate, seeded along (w_q, w_v, w_a). Works for every model (dense M included);
    /// O(n) residuals.
    pub fn residual_jacobian_by_columns(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        w: JacobianWeights,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.dofs();
        let lift = |x: &[f64]| x.iter().map(|&y| Dual64::from(y)).collect::<Vec<_>>();
        let (mut qd, mut vd, mut ad) = (lift(q), lift(v), lift(acc));
        let zero = Dual64::from(0.0);
        let mut work = Evaluation::<Dual64>::zeros(n);
        let mut res = DVector::from_element(n, zero);
        for k in 0..n {
            qd[k].eps = w.q;
            vd[k].eps = w.v;
            ad[k].eps = w.a;
            self.residual_into(&qd, &vd, &ad, [zero, zero], &mut work, &mut res);
            for i in 0..n {
                out[(i, k)] = res[i].eps;
            }
            qd[k].eps = 0.0;
            vd[k].eps = 0.0;
            ad[k].eps = 0.0;
        }
    }

    /// Total energy E = T + P \[J\]: ½Q̇ᵀM Q̇ plus the elastic and gravity potentials.
    pub fn total_energy(&self, q: &[f64], v: &[f64]) -> f64 {
        self.energy_and_damping_power(q, v).0
    }

    /// Power dissipated by damping, Q̇ᵀ D Q̇ \[W\].
    pub fn damping_power(&self, q: &[f64], v: &[f64]) -> f64 {
        self.energy_and_damping_power(q, v).1
    }

    /// [`Model::energy_and_damping_power`] for the node-clamped link 2.
    pub(crate) fn clamped_energy_and_damping_power(&self, q: &[f64], v: &[f64]) -> (f64, f64) {
        let (alpha, beta, joints) = self.damping_terms();
        let (t, te) = self.kinetic_energies(q, v);
        let (mut qkq, mut vkv) = (0.0, 0.0);
        let k = self.stiffness_at(q[1]);
        // K is symmetric, zero in the joint rows and banded in the elastic block: its
        // diagonal and twice its upper band, column by column.
        let n = q.len();
        let ks = k.as_slice();
        for i in 2..n {
            let col = &ks[i * n..(i + 1) * n];
            let (mut rq, mut rv) = (0.0, 0.0);
            for c in i + 1..stiffness_band(i, n).end {
                rq += col[c] * q[c];
                rv += col[c] * v[c];
            }
            qkq += q[i] * (col[i] * q[i] + 2.0 * rq);
            vkv += v[i] * (col[i] * v[i] + 2.0 * rv);
        }
        let damped = if joints { t } else { te };
        (
            t + 0.5 * qkq + self.gravity_potential(q),
            2.0 * alpha * damped + beta * vkv,
        )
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
        self.acceleration_system(q, v, acc, free)?.solve(f, acc)
    }

    /// The system M_ff·Q̈_f = −r(Q, Q̇, Q̈ with Q̈_f = 0, F = 0)_f + E_f·F for the accelerations
    /// of the `free` coordinates at (`q`, `v`), the others' accelerations taken from `acc`:
    /// one evaluation of M, C·Q̇ and G, and the factor of M_ff. `None` if M_ff is singular.
    /// Solve it for any joint force with [`AccelerationSystem::solve`].
    pub fn acceleration_system(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        free: &[usize],
    ) -> Option<AccelerationSystem> {
        let n = self.dofs();
        let mut work = Evaluation::zeros(n);
        let mut res = DVector::zeros(n);
        let mut a0 = acc.to_vec();
        for &i in free {
            a0[i] = 0.0;
        }
        self.evaluate_into(q, v, &mut work);
        self.assembled_residual(&work, q, v, &a0, [0.0; 2], &mut res);
        let mff = DMatrix::from_fn(free.len(), free.len(), |r, c| work.mass[(free[r], free[c])]);
        Some(AccelerationSystem {
            free: free.to_vec(),
            res0: DVector::from_fn(free.len(), |r, _| res[free[r]]),
            chol: mff.cholesky()?,
        })
    }
}

/// The factored system of [`Model::acceleration_system`], for any joint force.
#[derive(Clone, Debug)]
pub struct AccelerationSystem {
    free: Vec<usize>,
    /// r at Q̈_f = 0 without the joint forces, on the free rows.
    res0: DVector<f64>,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

impl AccelerationSystem {
    /// Writes the free coordinates' accelerations under joint forces `f` \[N or N·m\] into
    /// `acc`; `None` if they are not finite.
    pub fn solve(&self, f: [f64; 2], acc: &mut [f64]) -> Option<()> {
        let mut rhs = -&self.res0;
        for (r, &i) in self.free.iter().enumerate() {
            if i < 2 {
                rhs[r] += f[i];
            }
        }
        self.chol.solve_mut(&mut rhs);
        if rhs.iter().any(|x| !x.is_finite()) {
            return None;
        }
        for (r, &i) in self.free.iter().enumerate() {
            acc[i] = rhs[r];
        }
        Some(())
    }
}
