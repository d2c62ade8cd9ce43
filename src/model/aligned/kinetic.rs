//! The hub-aligned link 2's kinematics and kinetic terms: the covered length, the position of a
//! material point, the mass points, and M, C·Q̇, G element by element.

use super::domain::{at_hub, constant6};
use crate::ad::{Real, partial, seed};
use crate::beam::shape::hermite_of_length;
use crate::kinematics::Frame;
use crate::model::mass::{ElementBlock, Evaluation, add_element_block, for_each_in_pattern};
use crate::model::system::Model;
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual2, DualSVec};

impl Model {
    /// The length the elements cover: max(d2, d_min) \[m\] (a constant below d_min).
    pub(crate) fn covered_length<D: Real>(&self, q2: D) -> D {
        let d_min = self.aligned_data().min_free;
        if q2.re() > d_min { q2 } else { D::from(d_min) }
    }

    /// Base position \[m\] of material point `s` \[m\] of element j (1-based) with nodal values
    /// `u`, at joint coordinate `q2` = d2 (module docs): abscissa ξ = s − L2 + d2, element length
    /// l = max(d2, d_min)/n, x = s − (L2 − n·l) − (j−1)·l in the element. Generic in every input,
    /// so that J = ∂r/∂Q at fixed s, a_c along Q̇ and the literal Lagrangian of
    /// [`super::reference`] (s moving with Q) all come from this one formula.
    pub(crate) fn aligned_point<D: Real>(
        &self,
        frame: &Frame<D>,
        q2: D,
        j: usize,
        s: D,
        u: &[D; 4],
    ) -> [D; 2] {
        let l2 = self.geometry.l2;
        let d = self.covered_length(q2);
        let l = d / self.elements as f64;
        let x = s - l2 + d - l * (j - 1) as f64;
        let nn = hermite_of_length(x, l);
        let w = u[0] * nn[0] + u[1] * nn[1] + u[2] * nn[2] + u[3] * nn[3];
        frame.to_base(q2 + s - l2, w)
    }

    /// Calls `f(j, s, μ)` at every mass point of the hub-aligned link 2 at d2 = `q2`: the Gauss
    /// points of elements j = 1…n over the covered length (material coordinate s \[m\], mass
    /// μ \[kg\]), the payload at s = L2 on element n, and j = 0 for the rigid part inside the hub,
    /// s ∈ \[0, L2 − max(d2, d_min)\] (2-point Gauss: |ṙ|² is quadratic in s there). Generic:
    /// the points and weights move with d2, and a dual `q2` carries that motion (the boundary
    /// terms of the residual's derivative in d2, where the material acceleration jumps at the
    /// hub: ḋ2²·w″ just outside, zero inside).
    pub(crate) fn for_each_aligned_point<T: Real>(&self, q2: T, mut f: impl FnMut(usize, T, T)) {
        let a = self.aligned_data();
        let l2 = self.geometry.l2;
        let n = self.elements;
        let d = self.covered_length(q2);
        let l = d / n as f64;
        for j in 1..=n {
            for &(eta, w) in &a.points {
                f(j, l * ((j - 1) as f64 + eta) - d + l2, l * (self.m2 * w));
            }
        }
        if let Some(mt) = self.payload {
            f(n, T::from(l2), T::from(mt));
        }
        let inside = -d + l2;
        if inside.re() > 0.0 {
            for &(eta, w) in &a.inside {
                f(0, inside * eta, inside * (self.m2 * w));
            }
        }
    }

    /// [`Model::evaluate_into`] for the hub-aligned link 2: per point, J over the element's six
    /// local coordinates from first-order dual vectors (the deflection depends on d2 as well as
    /// on u, so the reduction to y = (q1, q2, w) of [`super::mass`] does not apply), a_c from a
    /// second-order dual along Q̇; the rigid part inside the hub on (q1, q2) alone.
    pub(crate) fn evaluate_aligned_into<T: Real>(
        &self,
        q: &[T],
        qd: &[T],
        out: &mut Evaluation<T>,
    ) {
        let zero = T::from(0.0);
        for_each_in_pattern(out.mass.nrows(), |i, k| out.mass[(i, k)] = zero);
        out.coriolis.fill(zero);
        out.gravity.fill(zero);
        let geo = &self.geometry;
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let frame_j = geo.link2_frame(seed::<6, _>(q[0], 0), seed::<6, _>(q[1], 1));
        let q2j = seed::<6, _>(q[1], 1);
        let (q1a, q2a) = (Dual2::new(q[0], qd[0], zero), Dual2::new(q[1], qd[1], zero));
        let frame_a = geo.link2_frame(q1a, q2a);
        let n = self.elements;
        let mut blocks = vec![
            (
                SMatrix::<T, 6, 6>::from_element(zero),
                SVector::<T, 6>::from_element(zero),
                SVector::<T, 6>::from_element(zero)
            );
            n + 1
        ];
        self.for_each_aligned_point(q[1], |j, s, mu| {
            let (uj, ua) = aligned_nodal_duals(q, qd, j);
            let (rj, ra) = if j == 0 {
                (
                    frame_j.to_base(q2j + constant6(s - geo.l2), constant6(zero)),
                    frame_a.to_base(q2a + Dual2::from_re(s - geo.l2), Dual2::from_re(zero)),
                )
            } else {
                (
                    self.aligned_point(&frame_j, q2j, j, constant6(s), &uj),
                    self.aligned_point(&frame_a, q2a, j, Dual2::from_re(s), &ua),
                )
            };
            let jac: [[T; 6]; 2] =
                std::array::from_fn(|c| std::array::from_fn(|m| partial(&rj[c], m)));
            let (m6, c6, g6) = &mut blocks[j];
            for c in 0..6 {
                let (xc, yc) = (jac[0][c] * mu, jac[1][c] * mu);
                for b in c..6 {
                    m6[(b, c)] += xc * jac[0][b] + yc * jac[1][b];
                }
                c6[c] += xc * ra[0].v2 + yc * ra[1].v2;
                g6[c] += xc * gv[0] + yc * gv[1];
            }
        });
        scatter_blocks(&blocks, out);
        let (m, c, g) = self.link1_terms(q[0], q1a);
        out.mass[(0, 0)] += m;
        out.coriolis[0] += c;
        out.gravity[0] += g;
    }
}

/// Element j's nodal values as first-order duals seeded over its six local coordinates (for J)
/// and as second-order duals along Q̇ (for a_c); node 0's (the hub's), and all of j = 0 (the
/// rigid part inside the hub), zero.
fn aligned_nodal_duals<T: Real>(
    q: &[T],
    qd: &[T],
    j: usize,
) -> ([DualSVec<T, 6>; 4], [Dual2<T>; 4]) {
    let zero = T::from(0.0);
    if j == 0 {
        let z = (constant6(zero), Dual2::from_re(zero));
        return ([z.0; 4], [z.1; 4]);
    }
    let o = 2 * j;
    (
        std::array::from_fn(|k| {
            if at_hub(j, k) {
                constant6(zero)
            } else {
                seed::<6, _>(q[o + k], 2 + k)
            }
        }),
        std::array::from_fn(|k| {
            if at_hub(j, k) {
                Dual2::from_re(zero)
            } else {
                Dual2::new(q[o + k], qd[o + k], zero)
            }
        }),
    )
}

/// Adds each element's block into `out` at its global indices (q1, q2, u_{2j−1} … u_{2j+2};
/// j = 0: q1, q2 alone).
fn scatter_blocks<T: Real>(blocks: &[ElementBlock<T>], out: &mut Evaluation<T>) {
    for (j, block) in blocks.iter().enumerate() {
        let (idx, k) = if j == 0 {
            ([0, 1, 0, 0, 0, 0], 2)
        } else {
            let o = 2 * j;
            ([0, 1, o, o + 1, o + 2, o + 3], 6)
        };
        add_element_block(out, &idx, k, block);
    }
}
