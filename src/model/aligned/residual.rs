//! The hub-aligned link 2's residual and its Jacobian, element by element.

use super::domain::{LocalState, at_hub, local_indices};
use crate::ad::{Real, partial};
use crate::beam::shape::hermite_of_length;
use crate::model::mass::for_each_in_pattern;
use crate::model::system::Model;
use nalgebra::{DMatrix, DVector, SVector};
use num_dual::{Dual2, DualSVec};

impl Model {
    /// Element j's rows of the residual r (paper eq. 2) for the hub-aligned link 2 (`j = 0`: the
    /// rigid part inside the hub, rows q1, q2), without forming M: the material form
    /// Σ_points μ·Jᵀ·(J·x + a_c − g), x = Q̈ + α·Q̇ (α on a joint row or column only when
    /// `damping.joints`), plus the element's elastic and β-damping forces K(l)·(u + β·u̇) and its
    /// part ½u_jᵀ·∂K/∂d2·u_j of the d2 row. Generic in the scalar: with T a dual vector over the
    /// six local coordinates it gives the element's block of the Newton matrix (O(n) in all).
    pub(crate) fn aligned_element_rows<T: Real>(
        &self,
        j: usize,
        st: &LocalState<T>,
        (alpha, beta, joints): (f64, f64, bool),
    ) -> [T; 6] {
        let zero = T::from(0.0);
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let k = if j == 0 { 2 } else { 6 };
        let (q, v) = (&st.q, &st.v);
        let frame = FrameParts::at(&self.geometry, q[0], q[1]);
        let deflection = ElementDeflection::new(self, j, st);
        // x for the joint rows (0) and the elastic rows (1).
        let x: [[T; 6]; 2] = std::array::from_fn(|elastic_row| {
            std::array::from_fn(|c| {
                let a = crate::model::mass::mass_damping(alpha, joints, elastic_row == 1, c);
                if c < k { st.a[c] + v[c] * a } else { zero }
            })
        });
        let same = joints || alpha == 0.0;
        let mut e = [zero; 6];
        let mut point = |s: T, mu: T| {
            let xa = q[1] + s - self.geometry.l2;
            let (w, wq2, nn, wd, wdd) = deflection.at(self, j, s);
            let (jac, ra) = frame.point_jacobian(xa, (w, wq2, nn, wd, wdd), v[0], v[1]);
            let accel = |x: &[T; 6]| {
                let (mut ax, mut ay) = (ra[0] - gv[0], ra[1] - gv[1]);
                for c in 0..k {
                    ax += jac[0][c] * x[c];
                    ay += jac[1][c] * x[c];
                }
                (ax * mu, ay * mu)
            };
            let joint = accel(&x[0]);
            let elastic = if same { joint } else { accel(&x[1]) };
            for r in 0..k {
                let (ax, ay) = if r < 2 { joint } else { elastic };
                e[r] += jac[0][r] * ax + jac[1][r] * ay;
            }
        };
        self.element_mass_points(j, q[1], &mut point);
        if j > 0 {
            self.add_element_elastic_rows(j, st, beta, &mut e);
        }
        e
    }

    /// Adds element j's elastic and β-damping forces (and its share of the d2 row) to its rows
    /// `e` ([`Model::aligned_elastic_rows`]).
    fn add_element_elastic_rows<T: Real>(
        &self,
        j: usize,
        st: &LocalState<T>,
        beta: f64,
        e: &mut [T; 6],
    ) {
        let (q, v) = (&st.q, &st.v);
        let stretch = self.aligned_stretch(q[1], v[1]);
        let u: [T; 4] = std::array::from_fn(|c| q[2 + c]);
        let ud: [T; 4] = std::array::from_fn(|c| v[2 + c]);
        let (rows, d2_row) = self.aligned_elastic_rows(j, &stretch, &u, &ud, beta);
        for r in 0..4 {
            e[2 + r] += rows[r];
        }
        e[1] += d2_row;
    }

    /// Calls `f(s, μ)` at the mass points of element j of the hub-aligned link 2 at d2 = `q2`
    /// (as [`Model::for_each_aligned_point`], one element at a time; `j = 0` the part inside the
    /// hub, the payload with element n).
    fn element_mass_points<T: Real>(&self, j: usize, q2: T, f: &mut impl FnMut(T, T)) {
        let a = self.aligned_data();
        let l2 = self.geometry.l2;
        let n = self.elements;
        let d = self.covered_length(q2);
        if j == 0 {
            let inside = -d + l2;
            if inside.re() > 0.0 {
                for &(eta, w) in &a.inside {
                    f(inside * eta, inside * (self.m2 * w));
                }
            }
            return;
        }
        let l = d / n as f64;
        for &(eta, w) in &a.points {
            f(l * ((j - 1) as f64 + eta) - d + l2, l * (self.m2 * w));
        }
        if let (Some(mt), true) = (self.payload, j == n) {
            f(T::from(l2), T::from(mt));
        }
    }

    /// The residual r of the hub-aligned link 2 into `res` (all 2n+4 rows), element by element
    /// ([`Model::aligned_element_rows`]), plus link 1 and the joint forces `f`.
    pub(crate) fn aligned_residual<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        acc: &[T],
        f: [T; 2],
        damping: (f64, f64, bool),
        res: &mut DVector<T>,
    ) {
        let zero = T::from(0.0);
        res.fill(zero);
        for j in 0..=self.elements {
            let (idx, k) = local_indices(j);
            let pick = |x: &[T]| std::array::from_fn(|c| if c < k { x[idx[c]] } else { zero });
            let st = LocalState {
                q: pick(q),
                v: pick(v),
                a: pick(acc),
            };
            let e = self.aligned_element_rows(j, &st, damping);
            for r in 0..k {
                res[idx[r]] += e[r];
            }
        }
        let (m, c, g) = self.link1_terms(q[0], Dual2::new(q[0], v[0], zero));
        let a1 = crate::model::mass::mass_damping(damping.0, damping.2, false, 0);
        res[0] += m * (acc[0] + v[0] * a1) + c - g;
        res[0] -= f[0];
        res[1] -= f[1];
    }

    /// w_q·∂r/∂Q + w_v·∂r/∂Q̇ + w_a·∂r/∂Q̈ of the hub-aligned link 2 into `out` (M's pattern;
    /// entries outside it untouched): each element's 6 × 6 block from one evaluation of its rows
    /// with dual vectors over its local coordinates, seeded along (w_q, w_v, w_a). O(n).
    pub(crate) fn aligned_jacobian(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        (wq, wv, wa): (f64, f64, f64),
        damping: (f64, f64, bool),
        out: &mut DMatrix<f64>,
    ) {
        type D6 = DualSVec<f64, 6>;
        for_each_in_pattern(self.dofs(), |i, k| out[(i, k)] = 0.0);
        for j in 0..=self.elements {
            let (idx, k) = local_indices(j);
            let lift = |x: &[f64], w: f64| -> [D6; 6] {
                std::array::from_fn(|c| {
                    if c < k {
                        let d = SVector::<f64, 6>::from_fn(|r, _| if r == c { w } else { 0.0 });
                        D6::new(x[idx[c]], num_dual::Derivative::some(d))
                    } else {
                        D6::from(0.0)
                    }
                })
            };
            let st = LocalState {
                q: lift(q, wq),
                v: lift(v, wv),
                a: lift(acc, wa),
            };
            let e = self.aligned_element_rows(j, &st, damping);
            for r in 0..k {
                for c in 0..k {
                    out[(idx[r], idx[c])] += partial(&e[r], c);
                }
            }
        }
        // link 1, on q1 alone
        let lift1 = |x: f64, w: f64| num_dual::Dual64::new(x, w);
        let q1 = lift1(q[0], wq);
        let (m, c, g) = self.link1_terms(q1, Dual2::new(q1, lift1(v[0], wv), lift1(0.0, 0.0)));
        let a1 = crate::model::mass::mass_damping(damping.0, damping.2, false, 0);
        let r0 = m * (lift1(acc[0], wa) + lift1(v[0], wv) * a1) + c - g;
        out[(0, 0)] += r0.eps;
    }
}

/// Frame 2 of a P joint 2 at (q1, q2) with its first and second derivatives in q1 (the frame
/// turns with q1 alone): the origin o, e1 = (cos, sin) and e2 = (−sin, cos), each as
/// [value, ∂/∂q1, ∂²/∂q1²], differentiated once per element by num-dual.
struct FrameParts<T> {
    o: [[T; 3]; 2],
    c: [T; 3],
    sn: [T; 3],
}

impl<T: Real> FrameParts<T> {
    fn at(geo: &crate::kinematics::Geometry, q1: T, q2: T) -> FrameParts<T> {
        let zero = T::from(0.0);
        let f = geo.link2_frame(Dual2::new(q1, T::from(1.0), zero), Dual2::from_re(q2));
        let parts = |d: &Dual2<T>| [d.re, d.v1, d.v2];
        FrameParts {
            o: [parts(&f.origin[0]), parts(&f.origin[1])],
            c: parts(&f.cos),
            sn: parts(&f.sin),
        }
    }

    fn e1(&self, i: usize) -> [T; 2] {
        [self.c[i], self.sn[i]]
    }

    fn e2(&self, i: usize) -> [T; 2] {
        [-self.sn[i], self.c[i]]
    }

    /// J = ∂r/∂(q1, q2, u) at fixed s and the velocity-product acceleration a_c of the point
    /// r = o(q1) + X·e1(q1) + w·e2(q1), X = `xa` the abscissa, from the deflection's
    /// (w, w_q2, N_m, ẇ, ẅ_c) and the joint rates (q̇1, q̇2), by the product rule:
    /// J = [o′ + X·e1′ + w·e2′, e1 + w_q2·e2, N_m·e2],
    /// a_c = (o″ + X·e1″ + w·e2″)·q̇1² + 2·(q̇2·e1′ + ẇ·e2′)·q̇1 + ẅ_c·e2.
    fn point_jacobian(
        &self,
        xa: T,
        (w, wq2, nn, wd, wdd): (T, T, [T; 4], T, T),
        v1: T,
        v2: T,
    ) -> ([[T; 6]; 2], [T; 2]) {
        let zero = T::from(0.0);
        let o = &self.o;
        let mut jac = [[zero; 6]; 2];
        let mut ac = [zero; 2];
        for cc in 0..2 {
            jac[cc][0] = o[cc][1] + self.e1(1)[cc] * xa + self.e2(1)[cc] * w;
            jac[cc][1] = self.e1(0)[cc] + self.e2(0)[cc] * wq2;
            for m in 0..4 {
                jac[cc][2 + m] = self.e2(0)[cc] * nn[m];
            }
            ac[cc] = (o[cc][2] + self.e1(2)[cc] * xa + self.e2(2)[cc] * w) * v1 * v1
                + (self.e1(1)[cc] * v2 + self.e2(1)[cc] * wd) * v1 * 2.0
                + self.e2(0)[cc] * wdd;
        }
        (jac, ac)
    }
}

/// Element j's nodal values and the covered length, as the deflection at its points needs them:
/// u (node 0's, at the hub, zero), u along Q̇ as second-order duals, d = max(d2, d_min) with its
/// derivative in q2 and along Q̇.
struct ElementDeflection<T> {
    u: [T; 4],
    ua: [Dual2<T>; 4],
    d_dual: num_dual::Dual<T>,
    d_a: Dual2<T>,
}

impl<T: Real> ElementDeflection<T> {
    fn new(model: &Model, j: usize, st: &LocalState<T>) -> ElementDeflection<T> {
        let zero = T::from(0.0);
        let (q, v) = (&st.q, &st.v);
        let u: [T; 4] = std::array::from_fn(|c| {
            if j == 0 || at_hub(j, c) {
                zero
            } else {
                q[2 + c]
            }
        });
        let ua: [Dual2<T>; 4] = std::array::from_fn(|c| {
            if j == 0 || at_hub(j, c) {
                Dual2::from_re(zero)
            } else {
                Dual2::new(q[2 + c], v[2 + c], zero)
            }
        });
        let q2d: num_dual::Dual<T> = num_dual::Dual::new(q[1], T::from(1.0));
        let q2a = Dual2::new(q[1], v[1], zero);
        ElementDeflection {
            u,
            ua,
            d_dual: model.covered_length(q2d),
            d_a: model.covered_length(q2a),
        }
    }

    /// (w, w_q2, N_m, ẇ, ẅ_c) at material point `s` \[m\] of element j: the deflection, its
    /// derivative in q2 at fixed s, the shape values (node 0's columns zero), and the deflection's
    /// first and second derivatives along Q̇ (all zero inside the hub, j = 0).
    fn at(&self, model: &Model, j: usize, s: T) -> (T, T, [T; 4], T, T) {
        let zero = T::from(0.0);
        if j == 0 {
            return (zero, zero, [zero; 4], zero, zero);
        }
        let (l2, n) = (model.geometry.l2, model.elements as f64);
        let (u, ua) = (&self.u, &self.ua);
        let l = self.d_dual / n;
        let xl = num_dual::Dual::from_re(s) - l2 + self.d_dual - l * (j - 1) as f64;
        let nd = hermite_of_length(xl, l);
        let nn: [T; 4] = std::array::from_fn(|m| if at_hub(j, m) { zero } else { nd[m].re });
        let mut wq2 = zero;
        for m in 0..4 {
            wq2 += nd[m].eps * u[m];
        }
        let la = self.d_a / n;
        let xla = Dual2::from_re(s) - l2 + self.d_a - la * (j - 1) as f64;
        let na = hermite_of_length(xla, la);
        let wa = na[0] * ua[0] + na[1] * ua[1] + na[2] * ua[2] + na[3] * ua[3];
        (wa.re, wq2, nn, wa.v1, wa.v2)
    }
}
