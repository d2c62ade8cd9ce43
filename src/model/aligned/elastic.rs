//! The hub-aligned link 2's elastic and β-damping terms: K(d2), the elastic forces, β·K on the
//! rates at fixed ξ, the gravity potential.

use super::domain::{SLOPE_POWER, Stretch, at_hub, moving_domain_rates};
use crate::ad::Real;
use crate::model::system::Model;
use nalgebra::{DMatrix, DVector};

impl Model {
    /// Adds the elastic and β-damping forces of the hub-aligned link 2 to the residual `res`:
    /// ∂P/∂Q + ∂R/∂Q̇ element by element ([`Model::aligned_elastic_rows`]).
    pub(crate) fn add_aligned_elastic<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        beta: f64,
        res: &mut DVector<T>,
    ) {
        let stretch = self.aligned_stretch(q[1], v[1]);
        for j in 1..=self.elements {
            let o = 2 * j;
            let u = self.aligned_u(q, j);
            let ud = self.aligned_u(v, j);
            let (rows, d2_row) = self.aligned_elastic_rows(j, &stretch, &u, &ud, beta);
            for r in 0..4 {
                if !at_hub(j, r) {
                    res[o + r] += rows[r];
                }
            }
            res[1] += d2_row;
        }
    }

    /// The stretch of the covered domain at d2 = `q2` moving at ḋ2 = `v2`: (K(l), ∂K/∂l, dl/dd2,
    /// g, ρ) with l = max(d2, d_min)/n, g = ∂ln(l)/∂d2 = 1/d2 above d_min \[1/m\] (0 below, where
    /// the elements do not move) and ρ = g·ḋ2 \[1/s\] the domain's relative stretch rate.
    pub(crate) fn aligned_stretch<T: Real>(&self, q2: T, v2: T) -> Stretch<T> {
        let a = self.aligned_data();
        let n = self.elements as f64;
        let (k, dk) = a.element_stiffness(self.covered_length(q2) / n);
        let g = self.stretch_gradient(q2);
        Stretch {
            k,
            dk,
            dl: if q2.re() > a.min_free { 1.0 / n } else { 0.0 },
            g,
            rate: g * v2,
        }
    }

    /// g = ∂ln(l)/∂d2 at d2 = `q2`: 1/d2 above d_min \[1/m\], 0 below (the elements do not move).
    fn stretch_gradient<T: Real>(&self, q2: T) -> T {
        if q2.re() > self.aligned_data().min_free {
            T::from(1.0) / q2
        } else {
            T::from(0.0)
        }
    }

    /// Element j's elastic and β-damping forces on the hub-aligned link 2 (SPEC §1, damping), with
    /// its nodal values `u` and rates `ud` (node 0's read as zeros): the elastic rows K(l)·u and
    /// the d2 row ½·uᵀ·∂K/∂l·u·dl/dd2 of the strain energy, plus the damping ∂R/∂Q̇ of Rayleigh's
    /// function R = ½·β·u̇*ᵀ·K(l)·u̇*, where u̇* is the rate of the nodal values at fixed
    /// ξ = (s − s_h)/d2 in the element's units: u̇*_c = u̇_c + [c a slope]·u_c·ρ (a slope
    /// ∂w/∂s = (∂w/∂ξ)/d2 changes at ρ = ḋ2/d2 when d2 moves at fixed shape; a displacement
    /// does not). Its elastic rows β·K·u̇*, its d2 row β·Σ_slopes u_c·g·(K·u̇*)_c: the force that
    /// β·K(d2)·u̇* in the moving domain's own coordinates (w_k, ∂w/∂ξ_k) is in these. Returns
    /// (the four local elastic rows, the d2 row).
    pub(crate) fn aligned_elastic_rows<T: Real>(
        &self,
        j: usize,
        st: &Stretch<T>,
        u: &[T; 4],
        ud: &[T; 4],
        beta: f64,
    ) -> ([T; 4], T) {
        let zero = T::from(0.0);
        let slope = |c: usize| SLOPE_POWER[c] == 1;
        let u: [T; 4] = std::array::from_fn(|c| if at_hub(j, c) { zero } else { u[c] });
        let star = moving_domain_rates(j, &u, ud, st.rate);
        let mut rows = [zero; 4];
        let mut d2_row = zero;
        for r in 0..4 {
            if at_hub(j, r) {
                continue;
            }
            let (mut f, mut damp) = (zero, zero);
            for c in 0..4 {
                f += st.k[r][c] * u[c];
                damp += st.k[r][c] * star[c];
                d2_row += st.dk[r][c] * u[r] * u[c] * (0.5 * st.dl);
            }
            damp *= beta;
            rows[r] = f + damp;
            if slope(r) {
                d2_row += u[r] * st.g * damp;
            }
        }
        (rows, d2_row)
    }

    /// ∂P/∂Q \[N, N·m\] of the strain energy at `q`: K·Q, and for the hub-aligned link 2
    /// K(d2)·Q plus the d2 row ½Σ u_jᵀ·∂K/∂d2·u_j.
    pub fn elastic_force(&self, q: &[f64]) -> Vec<f64> {
        if !self.hub_aligned() {
            return (&self.stiffness * DVector::from_column_slice(q))
                .iter()
                .copied()
                .collect();
        }
        let zero = vec![0.0; q.len()];
        let mut res = DVector::zeros(q.len());
        self.add_aligned_elastic(q, &zero, 0.0, &mut res);
        res.iter().copied().collect()
    }

    /// K(d2): the stiffness matrix of the hub-aligned link 2 at d2 = `q2` \[(2n+4)², zero in the
    /// joint rows and columns\].
    pub(crate) fn aligned_stiffness(&self, q2: f64) -> DMatrix<f64> {
        let n = self.elements;
        let (k, _) = self
            .aligned_data()
            .element_stiffness(self.covered_length(q2) / n as f64);
        let mut out = DMatrix::zeros(self.dofs(), self.dofs());
        for j in 1..=n {
            let o = 2 * j;
            for a in 0..4 {
                for b in 0..4 {
                    if !at_hub(j, a) && !at_hub(j, b) {
                        out[(o + a, o + b)] += k[a][b];
                    }
                }
            }
        }
        out
    }

    /// β·Bᵀ·K(d2)·B: the β part of D for the hub-aligned link 2 at `q` (u̇* = B·Q̇,
    /// [`moving_domain_rates`]): K(d2) on the elastic block, and a d2 row and column K·b, bᵀ·K·b
    /// with b the slopes' u_c·g (SPEC §1: in the moving domain's own coordinates D has no d2
    /// column; in these, whose slopes are ∂w/∂s, it has one).
    pub(crate) fn aligned_beta_damping(&self, q: &[f64], beta: f64) -> DMatrix<f64> {
        let k = self.aligned_stiffness(q[1]);
        let g = self.stretch_gradient(q[1]);
        let n = self.dofs();
        // b = ∂u̇*/∂ḋ2: u̇* at Q̇ = (0, 1, 0, …), element by element (shared nodes agree).
        let mut b = DVector::zeros(n);
        for j in 1..=self.elements {
            let bj = moving_domain_rates(j, &self.aligned_u(q, j), &[0.0; 4], g);
            for (c, x) in bj.into_iter().enumerate() {
                b[2 * j + c] = x;
            }
        }
        let kb = &k * &b;
        let mut out = k;
        for i in 0..n {
            out[(i, 1)] += kb[i];
            out[(1, i)] += kb[i];
        }
        out[(1, 1)] += b.dot(&kb);
        out * beta
    }

    /// The gravity potential of the hub-aligned link 2 and its payload, −Σ μ·g·r \[J\].
    pub(crate) fn aligned_gravity_potential(&self, q: &[f64], gv: [f64; 2]) -> f64 {
        let geo = &self.geometry;
        let frame = geo.link2_frame(q[0], q[1]);
        let mut p = 0.0;
        self.for_each_aligned_point(q[1], |j, s, mu| {
            let r = if j == 0 {
                frame.to_base(q[1] + s - geo.l2, 0.0)
            } else {
                self.aligned_point(&frame, q[1], j, s, &self.aligned_u(q, j))
            };
            p -= mu * (r[0] * gv[0] + r[1] * gv[1]);
        });
        p
    }

    /// Element j's nodal values (u_{2j−1} … u_{2j+2}) as the hub-aligned kinematics read them:
    /// node 0's (the hub's) as zeros.
    pub(crate) fn aligned_u<T: Copy + From<f64>>(&self, q: &[T], j: usize) -> [T; 4] {
        let o = 2 * j;
        std::array::from_fn(|k| if at_hub(j, k) { T::from(0.0) } else { q[o + k] })
    }
}
