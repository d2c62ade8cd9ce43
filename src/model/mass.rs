//! M(Q) and C(Q,Q̇)·Q̇ by automatic differentiation, element by element.
//!
//! The kinetic energy is T = ½ Σ_points μ·|ṙ|², with ṙ = J(Q)·Q̇ and J = ∂r/∂Q (μ: the mass a
//! quadrature point carries). T is exactly quadratic in Q̇, so
//!
//! - M = ∂²T/∂Q̇² = Σ μ·JᵀJ (paper eq. 9), with J = ∂r/∂Q_jg over the element's coordinates
//!   Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}), formed over the point's kinematic variables
//!   y = (q1, q2, w) (w = N(s)·u, its deflection) and spread by the chain rule through the
//!   linear map y = L·Q_jg (`Model::for_each_point`);
//! - C·Q̇ = Ṁ·Q̇ − ½ ∂(Q̇ᵀMQ̇)/∂Q (eq. 3) = Σ μ·Jᵀ·a_c, with a_c = Σ_kl ∂²r/∂Q_k∂Q_l Q̇_k Q̇_l
//!   the velocity-product acceleration, the second derivative of r along Q̇
//!   (d/dt ∂T/∂Q̇ − ∂T/∂Q = M·Q̈ + Σ μ·Jᵀ·a_c, since ∂ṙ/∂Q = J̇);
//!
//! A point's position is affine in its frame coordinates (x, w): r = o + x·e₁ + w·e₂, with the
//! origin o and the axes e₁, e₂ functions of (q1, q2) alone. num-dual differentiates the frame
//! once per evaluation (`Frames`: first-order dual vectors over (q1, q2), second-order duals
//! along Q̇), and J and a_c of each point follow by the product rule in the scalar `T`.
//! - G = Σ μ·Jᵀ·g, the generalized gravity force, only when gravity is set.
//!
//! Each element touches only its own six coordinates, so the cost is linear in n. The literal
//! num-dual Hessian of T and the literal eq. 3 are in [`super::reference`]; tests hold the two
//! equal to rounding.
//!
//! # References
//! My & Bien (2020), eqs. 3, 8–10, 16–17.

use super::Model;
use crate::ad::{Real, partial, seed};
use crate::beam::shape::deflection;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_dual::{Dual2, DualSVec};

/// M(Q), C(Q,Q̇)·Q̇ and G(Q) at one state; sizes `dim model.dofs()`. Generic in the scalar so
/// that num-dual can differentiate the equations of motion themselves (the implicit
/// integrator's Newton matrix); `f64` everywhere else.
#[derive(Clone, Debug)]
pub struct Evaluation<T: Real = f64> {
    /// M(Q) \[kg, kg·m, kg·m²\].
    pub mass: DMatrix<T>,
    /// C(Q,Q̇)·Q̇ \[N, N·m\].
    pub coriolis: DVector<T>,
    /// G(Q) = −∂P_g/∂Q \[N, N·m\]; zero without gravity.
    pub gravity: DVector<T>,
}

impl<T: Real> Evaluation<T> {
    /// Zeroed storage for a model with `dofs` coordinates.
    pub fn zeros(dofs: usize) -> Evaluation<T> {
        let z = T::from(0.0);
        Evaluation {
            mass: DMatrix::from_element(dofs, dofs, z),
            coriolis: DVector::from_element(dofs, z),
            gravity: DVector::from_element(dofs, z),
        }
    }
}

/// The frame of link 2 as the element kernels need it ([`Model::frames`]): its origin o and
/// axes (cos φ, sin φ), their partials over the joint coordinates and their rates along Q̇.
///
/// A point of link 2 at frame coordinates (x, w) sits at r = o + x·e₁ + w·e₂ with
/// e₁ = (cos φ, sin φ), e₂ = (−sin φ, cos φ), and o, φ depend on (q1, q2) alone, x on q2 alone
/// (P joint 2) or not at all. So J = ∂r/∂(q1, q2, w) and the velocity-product acceleration a_c
/// of every point follow from these per-frame numbers by a few products
/// ([`Model::for_each_point`]), the product rule written out instead of carried by dual
/// numbers point by point.
pub(crate) struct Frames<T: Real> {
    /// cos φ, sin φ.
    cos: T,
    sin: T,
    /// ∂o_c/∂q_k as `d_origin[k][c]` (k = 0, 1).
    d_origin: [[T; 2]; 2],
    /// ∂cos φ/∂q_k, ∂sin φ/∂q_k.
    d_cos: [T; 2],
    d_sin: [T; 2],
    /// d/dt and the velocity-product d²/dt² (Q̈ = 0) of cos φ and sin φ: `[first, second]`.
    cos_t: [T; 2],
    sin_t: [T; 2],
    /// The velocity-product d²o/dt² \[m/s²\].
    origin_tt: [T; 2],
    /// q2 and q̇2 (a P joint 2 moves the abscissa with them).
    q2: T,
    q2_rate: T,
}

/// An element's four nodal values and their rates (u_{2j−1} … u_{2j+2} and their Q̇), as
/// [`Model::element_blocks`] takes them.
pub(crate) type Local<T> = ([T; 4], [T; 4]);

/// An element's (M_j, lower triangle; (C·Q̇)_j; G_j) over its six local coordinates.
pub(crate) type ElementBlock<T> = (SMatrix<T, 6, 6>, SVector<T, 6>, SVector<T, 6>);

/// Adds `block` into `out` at the global indices `idx` of its first `k` local coordinates (M
/// from its lower triangle, symmetrically).
pub(crate) fn add_element_block<T: Real>(
    out: &mut Evaluation<T>,
    idx: &[usize; 6],
    k: usize,
    (m6, c6, g6): &ElementBlock<T>,
) {
    for c in 0..k {
        for b in c..k {
            let v = m6[(b, c)];
            out.mass[(idx[b], idx[c])] += v;
            if b != c {
                out.mass[(idx[c], idx[b])] += v;
            }
        }
        out.coriolis[idx[c]] += c6[c];
        out.gravity[idx[c]] += g6[c];
    }
}

/// The position of local coordinate m of Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}) in a point's
/// kinematic variables y = (q1, q2, w): ι(m).
pub(crate) const IOTA: [usize; 6] = [0, 1, 2, 2, 2, 2];

/// The entries n_m of the map y = L·Q_jg, L = diag(1, 1, N) at shape functions `nn`: local
/// coordinate m enters y_ι(m) with weight n_m = (1, 1, N_1 … N_4), so ∂/∂Q_m = n_m·∂/∂y_ι(m).
#[inline(always)]
pub(crate) fn spread_weights(nn: &[f64; 4]) -> [f64; 6] {
    [1.0, 1.0, nn[0], nn[1], nn[2], nn[3]]
}

/// One quadrature point's contribution μ·(JᵀJ, Jᵀa, Jᵀg) to an element's local blocks
/// (Jᵀg skipped when `g` is zero: no gravity).
#[inline(always)]
fn add_point<T: Real>(
    jac: &[[T; 6]; 2],
    a: [T; 2],
    mu: f64,
    g: [f64; 2],
    m6: &mut SMatrix<T, 6, 6>,
    c6: &mut SVector<T, 6>,
    g6: &mut SVector<T, 6>,
) {
    let [jx, jy] = jac;
    for c in 0..6 {
        let (xc, yc) = (jx[c] * mu, jy[c] * mu);
        for b in c..6 {
            m6[(b, c)] += xc * jx[b] + yc * jy[b];
        }
        c6[c] += xc * a[0] + yc * a[1];
        if g != [0.0, 0.0] {
            g6[c] += xc * g[0] + yc * g[1];
        }
    }
}

/// One point's share of an element's rows, e += Jᵀ·μ·(J·x + a_c − g) over N columns: `jac`
/// the point's velocity Jacobian \[m per coordinate unit\], `ac` its acceleration at x = 0
/// \[m/s²\], `gv` gravity \[m/s²\], `mu` its mass (quadrature weight) \[kg\], `x[0]` for the two joint rows and `x[1]`
/// for the elastic rows (`same`: they are equal).
#[inline(always)]
fn point_forces<T: Real, const N: usize>(
    e: &mut [T; N],
    [jx, jy]: &[[T; N]; 2],
    ac: [T; 2],
    gv: [f64; 2],
    mu: f64,
    x: &[[T; N]; 2],
    same: bool,
) {
    let accel = |x: &[T; N]| {
        let (mut ax, mut ay) = (ac[0] - gv[0], ac[1] - gv[1]);
        for c in 0..N {
            ax += jx[c] * x[c];
            ay += jy[c] * x[c];
        }
        (ax * mu, ay * mu)
    };
    let joint = accel(&x[0]);
    let elastic = if same { joint } else { accel(&x[1]) };
    for r in 0..N {
        let (ax, ay) = if r < 2 { joint } else { elastic };
        e[r] += jx[r] * ax + jy[r] * ay;
    }
}

/// The coefficient of M_rc·Q̇_c in the damping α·M (paper eq. 4) for a joint row
/// (`elastic_row` false) or an elastic row and column c: α, but 0 on a joint row or column when
/// `joints` (damping.joints) is false. The one place this rule is written: the residual's
/// element and assembled forms and its tangent use it.
#[inline(always)]
pub(crate) fn mass_damping(alpha: f64, joints: bool, elastic_row: bool, c: usize) -> f64 {
    if joints || (elastic_row && c >= 2) {
        alpha
    } else {
        0.0
    }
}

/// Calls `f(i, k)` for every entry of M's sparsity pattern (size `n`): rows and columns 0 and 1,
/// and |i − k| ≤ 3 among the elastic coordinates. O(n) entries.
#[inline(always)]
pub(crate) fn for_each_in_pattern(n: usize, mut f: impl FnMut(usize, usize)) {
    for i in 0..n {
        for k in 0..n.min(2) {
            f(i, k);
            if i >= 2 {
                f(k, i);
            }
        }
        if i >= 2 {
            for k in i.saturating_sub(3).max(2)..(i + 4).min(n) {
                f(i, k);
            }
        }
    }
}

/// The columns of row `i` (≥ 2) of K's pattern (size `n`): the band |i − k| ≤ 3 of the elastic
/// block (K is zero in the joint rows and columns, `Model::new`). O(n) entries in all.
#[inline(always)]
pub(crate) fn stiffness_band(i: usize, n: usize) -> std::ops::Range<usize> {
    i.saturating_sub(3).max(2)..(i + 4).min(n)
}

impl Model {
    /// Link 1, a rigid uniform rod of mass m1 from the joint-1 axis to O1: its μ·JᵀJ, μ·Jᵀa_c
    /// and μ·Jᵀg on q1 (2-point Gauss, exact). `q1a` is q1 as a second-order dual along Q̇.
    pub(crate) fn link1_terms<T: Real>(&self, q1: T, q1a: Dual2<T>) -> (T, T, T) {
        let zero = T::from(0.0);
        let (mut m, mut c, mut g) = (zero, zero, zero);
        if self.m1 <= 0.0 {
            return (m, c, g);
        }
        let geo = &self.geometry;
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let q1s = seed::<1, _>(q1, 0);
        for &(sigma, w) in &self.quad1 {
            let mu = self.m1 / geo.l1 * w;
            let r = geo.link1_point(q1s, sigma);
            let ra = geo.link1_point(q1a, sigma);
            let (jx, jy) = (partial(&r[0], 0), partial(&r[1], 0));
            m += (jx * jx + jy * jy) * mu;
            c += (jx * ra[0].v2 + jy * ra[1].v2) * mu;
            g += (jx * gv[0] + jy * gv[1]) * mu;
        }
        (m, c, g)
    }

    /// Calls `f(i, k)` for every entry of M that can be nonzero: the banded pattern of
    /// [`for_each_in_pattern`], or every entry with geometric stiffening (M is then dense).
    #[inline(always)]
    pub(crate) fn for_each_entry(&self, n: usize, mut f: impl FnMut(usize, usize)) {
        if self.stiffening.is_some() {
            for k in 0..n {
                for i in 0..n {
                    f(i, k);
                }
            }
        } else {
            for_each_in_pattern(n, f);
        }
    }

    /// One mass point of a stiffened element at material coordinate `s` \[m\] with shape values
    /// `nn` and foreshortening matrix `h` = H(x): (J, a_c) with J = ∂r/∂(q1, q2, u_1 … u_4,
    /// G_{j−1}) (rows x, y) and a_c the velocity-product acceleration; `u`, `ud` the element's
    /// nodal values and rates, `g` = (G_{j−1}, Ġ_{j−1}, G̈_{j−1}) (G̈ its velocity-product part).
    ///
    /// The point sits at frame coordinates (x, w), x = s − G_{j−1} − ½uᵀH·u (plus q2 − L2 on a
    /// P joint 2), w = N·u: r = o + x·e₁ + w·e₂ ([`Frames`]), so ∂r/∂q_k is as in
    /// `for_each_point`, ∂r/∂u_m = −(H·u)_m·e₁ + N_m·e₂, ∂r/∂G = −e₁, and along Q̇ (Q̈ = 0)
    /// ẋ = q̇2·\[P\] − Ġ − u̇ᵀH·u, ẍ = −G̈ − u̇ᵀH·u̇, ẅ = 0:
    /// a_c = ö + ẍ·e₁ + 2ẋ·ė₁ + x·ë₁ + 2ẇ·ė₂ + w·ë₂.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn stiffened_point<T: Real>(
        &self,
        fr: &Frames<T>,
        s: f64,
        nn: &[f64; 4],
        h: &super::stiffening::Hmat,
        u: &[T; 4],
        ud: &[T; 4],
        g: [T; 3],
    ) -> ([[T; 7]; 2], [T; 2]) {
        let zero = T::from(0.0);
        let geo = &self.geometry;
        let sliding = geo.configuration.joint2() == crate::robot::JointKind::Prismatic;
        let (cs, sn) = (fr.cos, fr.sin);
        let hu: [T; 4] = std::array::from_fn(|a| {
            let mut r = zero;
            for b in 0..4 {
                r += u[b] * h[a][b];
            }
            r
        });
        let hud: [T; 4] = std::array::from_fn(|a| {
            let mut r = zero;
            for b in 0..4 {
                r += ud[b] * h[a][b];
            }
            r
        });
        let (mut uhu, mut udhu, mut udhud) = (zero, zero, zero);
        for a in 0..4 {
            uhu += u[a] * hu[a];
            udhu += ud[a] * hu[a];
            udhud += ud[a] * hud[a];
        }
        let (x0, xd0) = if sliding {
            (fr.q2 + (s - geo.l2), fr.q2_rate)
        } else {
            (T::from(s), zero)
        };
        let xp = x0 - g[0] - uhu * 0.5;
        let xd = xd0 - g[1] - udhu;
        let xdd = -g[2] - udhud;
        let (w, wd) = (deflection(nn, u), deflection(nn, ud));
        let mut jx = [zero; 7];
        let mut jy = [zero; 7];
        for k in 0..2 {
            let (dc, ds) = (fr.d_cos[k], fr.d_sin[k]);
            jx[k] = fr.d_origin[k][0] + dc * xp - ds * w;
            jy[k] = fr.d_origin[k][1] + ds * xp + dc * w;
        }
        if sliding {
            jx[1] += cs;
            jy[1] += sn;
        }
        for m in 0..4 {
            jx[2 + m] = -(cs * hu[m]) - sn * nn[m];
            jy[2 + m] = -(sn * hu[m]) + cs * nn[m];
        }
        jx[6] = -cs;
        jy[6] = -sn;
        let (xd2, wd2) = (xd + xd, wd + wd);
        let ac = [
            fr.origin_tt[0] + cs * xdd + fr.cos_t[0] * xd2 + fr.cos_t[1] * xp
                - (fr.sin_t[0] * wd2 + fr.sin_t[1] * w),
            fr.origin_tt[1]
                + sn * xdd
                + fr.sin_t[0] * xd2
                + fr.sin_t[1] * xp
                + fr.cos_t[0] * wd2
                + fr.cos_t[1] * w,
        ];
        ([jx, jy], ac)
    }

    /// [`Model::evaluate_into`] with axial foreshortening in the kinematics
    /// ([`super::stiffening`]). Per point of element j the position depends on (q1, q2, u_j)
    /// and on G_{j−1} = Σ_{i<j}½u_iᵀH u_i; J is taken by dual vectors over those seven
    /// inputs and the G column is spread over the earlier elements' coordinates by the chain
    /// rule ∂r/∂u_p = ∂r/∂G·∂G/∂u_p. a_c comes from a second-order dual along Q̇ through G as
    /// well, so Ġ and G̈ enter exactly.
    fn evaluate_stiffened_into<T: Real>(&self, q: &[T], qd: &[T], out: &mut Evaluation<T>) {
        let zero = T::from(0.0);
        out.mass.fill(zero);
        out.coriolis.fill(zero);
        out.gravity.fill(zero);
        let fs = self
            .stiffening
            .as_ref()
            .expect("called only with stiffening");
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let le = self.element_length();
        let n = self.elements;
        let dofs = out.mass.nrows();
        let fr = self.frames([q[0], q[1]], [qd[0], qd[1]]);
        // G_{j−1}: value, gradient over Q, and its second-order dual along Q̇.
        let mut g_val = zero;
        let mut grad = vec![zero; dofs];
        let mut g_a = Dual2::from_re(zero);
        let mut grad_end = 2; // grad is zero from here on
        for j in 1..=n {
            let o = 2 * j;
            let idx = [0, 1, o, o + 1, o + 2, o + 3];
            let u: [T; 4] = std::array::from_fn(|k| q[o + k]);
            let ud: [T; 4] = std::array::from_fn(|k| qd[o + k]);
            let ua: [Dual2<T>; 4] = std::array::from_fn(|k| Dual2::new(q[o + k], qd[o + k], zero));
            let mut m7 = SMatrix::<T, 7, 7>::from_element(zero);
            let mut c7 = SVector::<T, 7>::from_element(zero);
            let mut g7 = SVector::<T, 7>::from_element(zero);
            let mut point = |x: f64, nn: &[f64; 4], h: &super::stiffening::Hmat, mu: f64| {
                let s = (j - 1) as f64 * le + x;
                let ([jx, jy], ac) =
                    self.stiffened_point(&fr, s, nn, h, &u, &ud, [g_val, g_a.v1, g_a.v2]);
                for c in 0..7 {
                    let (xc, yc) = (jx[c] * mu, jy[c] * mu);
                    for b in c..7 {
                        m7[(b, c)] += xc * jx[b] + yc * jy[b];
                    }
                    c7[c] += xc * ac[0] + yc * ac[1];
                    g7[c] += xc * gv[0] + yc * gv[1];
                }
            };
            for (x, w, nn, h) in &fs.points {
                point(*x, nn, h, self.m2 * w);
            }
            if let (Some(mt), true) = (self.payload, j == n) {
                point(le, &[0.0, 0.0, 1.0, 0.0], &fs.element_h, mt);
            }
            add_stiffened_block(out, &idx, (&mut m7, &c7, &g7), &grad[..grad_end]);
            // Add element j to G: value, gradient H(le)·u_j, dual along Q̇.
            let uf: [T; 4] = std::array::from_fn(|k| q[o + k]);
            g_val += super::stiffening::half_quadratic(&fs.element_h, &uf);
            g_a += super::stiffening::half_quadratic(&fs.element_h, &ua);
            for a in 0..4 {
                for b in 0..4 {
                    grad[o + a] += uf[b] * fs.element_h[a][b];
                }
            }
            grad_end = o + 4;
        }
        let (m, c, g) = self.link1_terms(q[0], Dual2::new(q[0], qd[0], zero));
        out.mass[(0, 0)] += m;
        out.coriolis[0] += c;
        out.gravity[0] += g;
    }

    /// Link 2's rows of the equations of motion with geometric stiffening, without forming the
    /// dense M (the stiffened counterpart of [`Model::element_forces`]), added to `res`:
    ///
    /// e = Σ_points μ·J_Qᵀ·(J_Q·x + a_c − g), x = Q̈ + α·Q̇,
    ///
    /// with J_Q = ∂r/∂Q the full Jacobian of a point of element j. Its position depends on Q
    /// through the local inputs y = (q1, q2, u_j, G_{j−1}) ([`Model::stiffened_point`]), so
    /// J_Q·x = J_y·(x_local, ∇G_{j−1}·x) and J_Qᵀρ puts J_yᵀρ on the local rows and its G
    /// component times ∇G_{j−1} on every earlier elastic row. ∇G_{j−1}·x is a running sum over
    /// the elements, and Σ_j ∇G_{j−1}·e_G,j = Σ_i ∇g_i·Σ_{j>i} e_G,j (g_i = ½u_iᵀH(le)u_i) a
    /// suffix sum, so the cost is O(n) where the assembled form is O(n²) (and forming M,
    /// O(n³)). α as in [`mass_damping`]: `x[0]` for the joint rows, `x[1]` for the elastic ones
    /// (∇G only has elastic columns). Equal to the assembled form to rounding (`tests/model/`).
    pub(crate) fn stiffened_element_rows<T: Real>(
        &self,
        q: &[T],
        v: &[T],
        acc: &[T],
        (alpha, joints): (f64, bool),
        res: &mut DVector<T>,
    ) {
        let zero = T::from(0.0);
        let fs = self
            .stiffening
            .as_ref()
            .expect("called only with stiffening");
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let le = self.element_length();
        let n = self.elements;
        let fr = self.frames([q[0], q[1]], [v[0], v[1]]);
        let eh = &fs.element_h;
        // (G, Ġ, G̈) of G_{j−1}, and ∇G_{j−1}·x for the joint rows' and the elastic rows' x
        let mut g = [zero; 3];
        let mut gx = [zero; 2];
        let mut e_g = Vec::with_capacity(n);
        for j in 1..=n {
            let o = 2 * j;
            let idx = [0, 1, o, o + 1, o + 2, o + 3];
            let u: [T; 4] = std::array::from_fn(|k| q[o + k]);
            let ud: [T; 4] = std::array::from_fn(|k| v[o + k]);
            // x over y = (q1, q2, u_1 … u_4, G) for either row type
            let x: [[T; 7]; 2] = std::array::from_fn(|tau| {
                std::array::from_fn(|c| {
                    if c < 6 {
                        acc[idx[c]] + v[idx[c]] * mass_damping(alpha, joints, tau == 1, c)
                    } else {
                        gx[tau]
                    }
                })
            });
            let same = joints || alpha == 0.0;
            let mut e = [zero; 7];
            let mut point = |s: f64, nn: &[f64; 4], h: &super::stiffening::Hmat, mu: f64| {
                let (jac, ac) = self.stiffened_point(&fr, s, nn, h, &u, &ud, g);
                point_forces(&mut e, &jac, ac, gv, mu, &x, same);
            };
            for (x, w, nn, h) in &fs.points {
                point((j - 1) as f64 * le + x, nn, h, self.m2 * w);
            }
            if let (Some(mt), true) = (self.payload, j == n) {
                point(self.geometry.l2, &[0.0, 0.0, 1.0, 0.0], eh, mt);
            }
            for r in 0..6 {
                res[idx[r]] += e[r];
            }
            e_g.push(e[6]);
            // add element j to G: g_j = ½uᵀHu, ġ_j = u̇ᵀHu, g̈_j = u̇ᵀHu̇, ∇g_j·x = (Hu)·x_u
            for a in 0..4 {
                let (mut hu, mut hud) = (zero, zero);
                for b in 0..4 {
                    hu += u[b] * eh[a][b];
                    hud += ud[b] * eh[a][b];
                }
                g[0] += u[a] * hu * 0.5;
                g[1] += ud[a] * hu;
                g[2] += ud[a] * hud;
                for (tau, gxt) in gx.iter_mut().enumerate() {
                    *gxt += hu * x[tau][2 + a];
                }
            }
        }
        // Σ_i ∇g_i·Σ_{j>i} e_G,j
        let mut suffix = zero;
        for i in (1..=n).rev() {
            let o = 2 * i;
            let u: [T; 4] = std::array::from_fn(|k| q[o + k]);
            for a in 0..4 {
                let mut hu = zero;
                for b in 0..4 {
                    hu += u[b] * eh[a][b];
                }
                res[o + a] += hu * suffix;
            }
            suffix += e_g[i - 1];
        }
    }

    /// [`Model::evaluate_into`] for the node-clamped link 2 (with or without stiffening).
    pub(crate) fn clamped_evaluate_into<T: Real>(
        &self,
        q: &[T],
        qd: &[T],
        out: &mut Evaluation<T>,
    ) {
        if self.stiffening.is_some() {
            return self.evaluate_stiffened_into(q, qd, out);
        }
        let zero = T::from(0.0);
        // M's pattern is the joint rows and columns plus the band |i − k| ≤ 3 of the elastic
        // block; only it is zeroed and written (entries outside stay zero), so the cost stays
        // linear in n.
        for_each_in_pattern(out.mass.nrows(), |i, k| out.mass[(i, k)] = zero);
        out.coriolis.fill(zero);
        out.gravity.fill(zero);
        let elastic = self.elements > 0;
        let frames = self.frames([q[0], q[1]], [qd[0], qd[1]]);
        for j in 1..=self.elements.max(1) {
            let local = elastic.then(|| {
                let o = 2 * j;
                (
                    std::array::from_fn(|k| q[o + k]),
                    std::array::from_fn(|k| qd[o + k]),
                )
            });
            let block = self.element_blocks(j, &frames, local);
            let idx = [0, 1, 2 * j, 2 * j + 1, 2 * j + 2, 2 * j + 3];
            add_element_block(out, &idx, if elastic { 6 } else { 2 }, &block);
        }
        let (m, c, g) = self.link1_terms(q[0], Dual2::new(q[0], qd[0], zero));
        out.mass[(0, 0)] += m;
        out.coriolis[0] += c;
        out.gravity[0] += g;
    }

    /// The frame of link 2 and its derivatives ([`Frames`]): num-dual dual vectors seeded on
    /// (q1, q2) for the partials, second-order duals along (q̇1, q̇2) for the rates. Shared by
    /// every element.
    pub(crate) fn frames<T: Real>(&self, q: [T; 2], qd: [T; 2]) -> Frames<T> {
        let zero = T::from(0.0);
        let geo = &self.geometry;
        let (q1j, q2j) = (seed::<2, _>(q[0], 0), seed::<2, _>(q[1], 1));
        let (q1a, q2a) = (Dual2::new(q[0], qd[0], zero), Dual2::new(q[1], qd[1], zero));
        let fj = geo.link2_frame(q1j, q2j);
        let fa = geo.link2_frame(q1a, q2a);
        Frames {
            cos: fj.cos.re,
            sin: fj.sin.re,
            d_origin: std::array::from_fn(|k| {
                [partial(&fj.origin[0], k), partial(&fj.origin[1], k)]
            }),
            d_cos: std::array::from_fn(|k| partial(&fj.cos, k)),
            d_sin: std::array::from_fn(|k| partial(&fj.sin, k)),
            cos_t: [fa.cos.v1, fa.cos.v2],
            sin_t: [fa.sin.v1, fa.sin.v2],
            origin_tt: [fa.origin[0].v2, fa.origin[1].v2],
            q2: q[1],
            q2_rate: qd[1],
        }
    }

    /// Calls `f(J, a_c, μ)` at every quadrature point of link-2 element j (payload included on
    /// the last element): J = ∂r/∂Q_jg, the Jacobian of the point's base position r over
    /// Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}) (rows x, y), a_c its velocity-product acceleration
    /// (the second-order dual along Q̇), μ its mass \[kg\]. `local`: the element's nodal values
    /// and rates; `None` for the rigid robot (one segment, no elastic coordinates).
    ///
    /// r depends on Q_jg only through y = (q1, q2, w), w = N(s)·u the deflection, a linear map
    /// y = L·Q_jg with L = diag(1, 1, N). So J is formed over y's three variables, and
    /// J_cm = n_m·∂r_c/∂y_ι(m) (n = (1, 1, N_1 … N_4), [`IOTA`]) by the chain rule; a_c along Q̇
    /// is a_c along ẏ = L·Q̇. With r = o + x·e₁ + w·e₂ ([`Frames`]) and x = q2 + s − L2
    /// (P joint 2) or s (R joint 2),
    ///
    /// ∂r/∂q_k = ∂o/∂q_k + x·∂e₁/∂q_k + w·∂e₂/∂q_k + ∂x/∂q_k·e₁, ∂r/∂w = e₂,
    /// a_c = ö + x·ë₁ + 2ẋ·ė₁ + w·ë₂ + 2ẇ·ė₂
    ///
    /// (ë the velocity-product second rates, ẍ = ẅ = 0 at Q̈ = 0).
    #[inline(always)]
    fn for_each_point<T: Real>(
        &self,
        j: usize,
        fr: &Frames<T>,
        local: Option<Local<T>>,
        mut f: impl FnMut(&[[T; 6]; 2], [T; 2], f64),
    ) {
        let zero = T::from(0.0);
        let geo = &self.geometry;
        let elastic = local.is_some();
        let sliding = geo.configuration.joint2() == crate::robot::JointKind::Prismatic;
        let (u, ud) = local.unwrap_or(([zero; 4], [zero; 4]));
        let (c, sn) = (fr.cos, fr.sin);
        // ∂r/∂w = e₂ (zero on a rigid link 2)
        let jw = if elastic { [-sn, c] } else { [zero, zero] };
        self.for_each_mass_point(j, |s, nn, mu| {
            let (w, wd) = (deflection(nn, &u), deflection(nn, &ud));
            let (x, xd) = if sliding {
                (fr.q2 + (s - geo.l2), fr.q2_rate)
            } else {
                (T::from(s), zero)
            };
            let mut jy = [[zero; 3]; 2];
            for k in 0..2 {
                let (dc, ds) = (fr.d_cos[k], fr.d_sin[k]);
                jy[0][k] = fr.d_origin[k][0] + dc * x - ds * w;
                jy[1][k] = fr.d_origin[k][1] + ds * x + dc * w;
            }
            if sliding {
                jy[0][1] += c;
                jy[1][1] += sn;
            }
            jy[0][2] = jw[0];
            jy[1][2] = jw[1];
            let (xd2, wd2) = (xd + xd, wd + wd);
            let ac = [
                fr.origin_tt[0] + fr.cos_t[1] * x + fr.cos_t[0] * xd2
                    - (fr.sin_t[1] * w + fr.sin_t[0] * wd2),
                fr.origin_tt[1]
                    + fr.sin_t[1] * x
                    + fr.sin_t[0] * xd2
                    + fr.cos_t[1] * w
                    + fr.cos_t[0] * wd2,
            ];
            let n6 = spread_weights(nn);
            let jac: [[T; 6]; 2] =
                std::array::from_fn(|c| std::array::from_fn(|m| jy[c][IOTA[m]] * n6[m]));
            f(&jac, ac, mu);
        });
    }

    /// Calls `f(s, N(s), μ)` at every mass point of link-2 element j (1-based; j = 1 for the
    /// rigid robot): the Gauss points of M (material coordinate s \[m\], shape values, mass
    /// \[kg\]), and the payload on the last element.
    #[inline(always)]
    pub(crate) fn for_each_mass_point(&self, j: usize, mut f: impl FnMut(f64, &[f64; 4], f64)) {
        let le = self.element_length();
        for (x, w, nn) in &self.quad2 {
            f((j - 1) as f64 * le + x, nn, self.m2 * w);
        }
        if let (Some(mt), true) = (self.payload, j == self.elements.max(1)) {
            f(self.geometry.l2, &[0.0, 0.0, 1.0, 0.0], mt);
        }
    }

    /// Element j's local blocks over Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}): μ·JᵀJ (lower
    /// triangle, \[kg…\]), μ·Jᵀa_c and μ·Jᵀg, payload included on the last element. `local` as
    /// in [`Model::for_each_point`].
    pub(crate) fn element_blocks<T: Real>(
        &self,
        j: usize,
        fr: &Frames<T>,
        local: Option<Local<T>>,
    ) -> ElementBlock<T> {
        let zero = T::from(0.0);
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let mut m6 = SMatrix::<T, 6, 6>::from_element(zero);
        let mut c6 = SVector::<T, 6>::from_element(zero);
        let mut g6 = SVector::<T, 6>::from_element(zero);
        self.for_each_point(j, fr, local, |jac, ac, mu| {
            add_point(jac, ac, mu, gv, &mut m6, &mut c6, &mut g6);
        });
        (m6, c6, g6)
    }

    /// Element j's rows of the equations of motion (paper eq. 2) over its k local coordinates
    /// Q_jg (k = 6, or 2 for the rigid robot), without forming its blocks:
    ///
    /// e = Σ_points μ·Jᵀ·(J·x + a_c − g) = M_j·x + (C·Q̇)_j − G_j, x = Q̈ + α·Q̇,
    ///
    /// (J·x + a_c is the point's acceleration r̈ when α = 0: d/dt ∂T/∂Q̇ − ∂T/∂Q = Σ μ·Jᵀ·r̈),
    /// with α on a joint row or column only when `joints` (damping.joints) is true, so that the
    /// joint rows and the elastic rows may see different x. `la`, `lv`: the local Q̈, Q̇ (zero
    /// beyond k). Equal to M_j·x + C_j − G_j from [`Model::element_blocks`] in exact arithmetic
    /// (`tests/model/` holds the residual equal to the assembled form to rounding), in about
    /// half the operations: no 6 × 6 block, only a 2-vector per point.
    pub(crate) fn element_forces<T: Real>(
        &self,
        j: usize,
        fr: &Frames<T>,
        local: Option<Local<T>>,
        (la, lv, k): (&[T; 6], &[T; 6], usize),
        (alpha, joints): (f64, bool),
    ) -> [T; 6] {
        let zero = T::from(0.0);
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        // x = Q̈ + α·Q̇ on the local columns, for the joint rows (0) and the elastic rows (1).
        let x: [[T; 6]; 2] = std::array::from_fn(|elastic_row| {
            std::array::from_fn(|c| {
                let a = mass_damping(alpha, joints, elastic_row == 1, c);
                if c < k { la[c] + lv[c] * a } else { zero }
            })
        });
        let same = joints || alpha == 0.0;
        let mut e = [zero; 6];
        self.for_each_point(j, fr, local, |jac, ac, mu| {
            // (all six columns: x is zero beyond k, and so are J's columns on a rigid link 2;
            // the fixed bounds let the loops unroll)
            point_forces(&mut e, jac, ac, gv, mu, &x, same);
        });
        e
    }

    /// [`Model::kinetic_energies`] for the node-clamped link 2.
    pub(crate) fn clamped_kinetic_energies(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let geo = &self.geometry;
        let (mut t, mut te) = self.link1_kinetic_energies(q, qd);
        // Link 2: a point at frame coordinates (x, w) moves at
        // ṙ = ȯ + ẋ·e₁ + x·ė₁ + ẇ·e₂ + w·ė₂ (see `Frames`); without the joint rates
        // ȯ = ė = 0 and ẋ keeps only its elastic part (the foreshortening's).
        let fr = self.frames([q[0], q[1]], [qd[0], qd[1]]);
        let rate = |d: [f64; 2]| d[0] * qd[0] + d[1] * qd[1];
        let od = [
            rate([fr.d_origin[0][0], fr.d_origin[1][0]]),
            rate([fr.d_origin[0][1], fr.d_origin[1][1]]),
        ];
        let (c, sn) = (fr.cos, fr.sin);
        let (cd, sd) = (rate(fr.d_cos), rate(fr.d_sin));
        let sliding = geo.configuration.joint2() == crate::robot::JointKind::Prismatic;
        let abscissa = |s: f64| if sliding { q[1] + (s - geo.l2) } else { s };
        let q2d = if sliding { qd[1] } else { 0.0 };
        let mut add = |x: f64, w: f64, xd_e: f64, wd: f64, mu: f64| {
            let xd = xd_e + q2d;
            let vx = od[0] + xd * c + x * cd - (wd * sn + w * sd);
            let vy = od[1] + xd * sn + x * sd + wd * c + w * cd;
            t += 0.5 * mu * (vx * vx + vy * vy);
            te += 0.5 * mu * (xd_e * xd_e + wd * wd);
        };
        let le = self.element_length();
        let n = self.elements;
        // G_{j−1} and its rate
        let (mut g, mut gd) = (0.0, 0.0);
        for j in 1..=n.max(1) {
            let (u, ud): ([f64; 4], [f64; 4]) = if n > 0 {
                (
                    std::array::from_fn(|k| q[2 * j + k]),
                    std::array::from_fn(|k| qd[2 * j + k]),
                )
            } else {
                ([0.0; 4], [0.0; 4])
            };
            let s0 = (j - 1) as f64 * le;
            match &self.stiffening {
                None => {
                    for (x, w, nn) in &self.quad2 {
                        let (wv, wd) = (deflection(nn, &u), deflection(nn, &ud));
                        add(abscissa(s0 + x), wv, 0.0, wd, self.m2 * w);
                    }
                    if let (Some(mt), true) = (self.payload, j == n.max(1)) {
                        add(abscissa(geo.l2), u[2], 0.0, ud[2], mt);
                    }
                }
                Some(fs) => {
                    let quad = |h: &super::stiffening::Hmat| {
                        super::stiffening::half_quadratic_and_rate(h, &u, &ud)
                    };
                    for (x, w, nn, h) in &fs.points {
                        let (v, r) = quad(h);
                        let (wv, wd) = (deflection(nn, &u), deflection(nn, &ud));
                        add(abscissa(s0 + x) - g - v, wv, -gd - r, wd, self.m2 * w);
                    }
                    let (v, r) = quad(&fs.element_h);
                    g += v;
                    gd += r;
                    if let (Some(mt), true) = (self.payload, j == n) {
                        add(abscissa(geo.l2) - g, u[2], -gd, ud[2], mt);
                    }
                }
            }
        }
        (t, te)
    }

    /// Link 1's share of (T, T_e) \[J\] of [`Model::kinetic_energies`]: its points' velocities
    /// along the two rate vectors (Q̇, and Q̇ without the joints), from a dual vector.
    fn link1_kinetic_energies(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        type D2 = DualSVec<f64, 2>;
        let geo = &self.geometry;
        let (mut t, mut te) = (0.0, 0.0);
        if self.m1 > 0.0 {
            let e = SVector::<f64, 2>::new(qd[0], 0.0);
            let q1 = D2::new(q[0], num_dual::Derivative::some(e));
            for &(sigma, w) in &self.quad1 {
                let r = geo.link1_point(q1, sigma);
                let mu = self.m1 / geo.l1 * w;
                for c in &r {
                    let d = c.eps.0.as_ref().map_or([0.0; 2], |v| [v[0], v[1]]);
                    t += 0.5 * mu * d[0] * d[0];
                    te += 0.5 * mu * d[1] * d[1];
                }
            }
        }
        (t, te)
    }

    /// The element mass matrix M_j (paper eqs. 8–10): the contribution of link-2 element `j`
    /// (1-based, 1 ≤ j ≤ n) alone, over Q_jg = (q1, q2, u_{2j−1}, u_{2j}, u_{2j+1}, u_{2j+2}),
    /// at state `q` (length [`Model::dofs`]). Dual vectors over all six local coordinates (not
    /// the reduced y = (q1, q2, w) of [`Model::evaluate_into`], so that the two routes check
    /// each other); no link 1, no payload.
    pub fn element_mass_matrix(&self, j: usize, q: &[f64]) -> SMatrix<f64, 6, 6> {
        let geo = &self.geometry;
        let le = self.element_length();
        let frame = geo.link2_frame(seed::<6, _>(q[0], 0), seed::<6, _>(q[1], 1));
        let q2 = seed::<6, _>(q[1], 1);
        let o = 2 * j;
        let u: [DualSVec<f64, 6>; 4] = std::array::from_fn(|k| seed::<6, _>(q[o + k], 2 + k));
        let mut m6 = SMatrix::<f64, 6, 6>::zeros();
        let (mut c6, mut g6) = (SVector::zeros(), SVector::zeros());
        for (x, w, nn) in &self.quad2 {
            let r = geo.link2_point(&frame, q2, (j - 1) as f64 * le + x, deflection(nn, &u));
            let jac = std::array::from_fn(|c| std::array::from_fn(|m| partial(&r[c], m)));
            add_point(
                &jac,
                [0.0, 0.0],
                self.m2 * w,
                [0.0, 0.0],
                &mut m6,
                &mut c6,
                &mut g6,
            );
        }
        for c in 0..6 {
            for b in c + 1..6 {
                m6[(c, b)] = m6[(b, c)];
            }
        }
        m6
    }

    /// M(Q), C·Q̇ and G at (`q`, `qd`).
    pub fn evaluate<T: Real>(&self, q: &[T], qd: &[T]) -> Evaluation<T> {
        let mut out = Evaluation::zeros(self.dofs());
        self.evaluate_into(q, qd, &mut out);
        out
    }

    /// M(Q) alone.
    pub fn mass_matrix<T: Real>(&self, q: &[T]) -> DMatrix<T> {
        self.evaluate(q, &vec![T::from(0.0); q.len()]).mass
    }
}

/// Adds element j's 7×7 block of the stiffened model (its six local coordinates and the
/// foreshortening G_{j−1} of the elements before it, lower triangle filled here) into `out` at
/// `idx`, the G column spread over the earlier coordinates by ∂G_{j−1}/∂Q (`grad`, zero past
/// its length).
fn add_stiffened_block<T: Real>(
    out: &mut Evaluation<T>,
    idx: &[usize; 6],
    (m7, c7, g7): (&mut SMatrix<T, 7, 7>, &SVector<T, 7>, &SVector<T, 7>),
    grad: &[T],
) {
    for c in 0..7 {
        for b in 0..c {
            m7[(b, c)] = m7[(c, b)];
        }
    }
    // Local block.
    for a in 0..6 {
        for b in 0..6 {
            out.mass[(idx[a], idx[b])] += m7[(a, b)];
        }
        out.coriolis[idx[a]] += c7[a];
        out.gravity[idx[a]] += g7[a];
    }
    // The G column spread over the earlier coordinates 2..grad.len().
    for p in 2..grad.len() {
        let gp = grad[p];
        for a in 0..6 {
            let v = m7[(a, 6)] * gp;
            out.mass[(idx[a], p)] += v;
            out.mass[(p, idx[a])] += v;
        }
        for p2 in 2..grad.len() {
            out.mass[(p, p2)] += m7[(6, 6)] * gp * grad[p2];
        }
        out.coriolis[p] += c7[6] * gp;
        out.gravity[p] += g7[6] * gp;
    }
}
