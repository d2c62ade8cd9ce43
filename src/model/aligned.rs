//! The hub-aligned link 2 (SPEC §1, `link2.hub = "aligned"`): a sliding beam whose n elements
//! cover its free part, from the hub to the tip, and move with it.
//!
//! # Kinematics
//!
//! Link 2 is one material body, s ∈ \[0, L2\], sliding through the rigid hub at O1 along X2
//! (a P joint 2). With d2 the free length, the hub sits at s_h = L2 − d2 and the material point s
//! is at frame-2 abscissa ξ = s − L2 + d2 (paper eq. 5). The deflection of the free part is
//! interpolated in ξ, not in s: n elements of length l = d2/n, element j over
//! ξ ∈ \[(j−1)·l, j·l\], with the cubic Hermite functions of the current length,
//!
//! w(ξ) = Σ_k N_k(x; l)·u_k, x = ξ − (j−1)·l (N2, N4 scale with l),
//!
//! node k at ξ_k = k·l carrying (w, ∂w/∂ξ) = (u_{2k+1}, u_{2k+2}). Node 0 sits at the hub and is
//! clamped for every d2: nothing is captured or released while the link slides. Its coordinates
//! u1, u2 keep their place in Q (SPEC's layout) but the kinematics read them as the hub's zeros,
//! so they enter neither T nor P (their rows and columns of M, K, D are zero). The part inside the
//! hub, s ∈ \[0, L2 − d2\], is straight and moves rigidly with frame 2.
//!
//! # Energies, and the material flowing through the hub
//!
//! The kinetic energy is that of the material, T2 = ½∫₀^{L2} m2·|ṙ(s)|² ds, with the velocity of
//! the material point s (fixed s), so that ṙ includes the transport terms: the element length
//! and the point's place in its element change with d2, ∂w/∂d2|_s = (1 − (j−1)/n)·∂N/∂x·u +
//! (1/n)·∂N/∂l·u (material sliding out of the hub at ḋ2 carries the slope w′·ḋ2). The strain
//! energy is that of the free part, P = ½Σ_j u_jᵀ·K(l)·u_j, K(l) the Hermite element matrix at
//! the current length (EI/l³ scaling, `Aligned::element_stiffness`); its gradient has a d2 row,
//! ½Σ u_jᵀ·∂K/∂d2·u_j: the strain energy the free part gains or loses as material flows through
//! the hub. Both integrals run over domains that move with d2; since the velocity field and the
//! point positions are continuous at the hub (w = ∂w/∂ξ = 0 on both sides), the boundary terms of
//! Lagrange's equations cancel and the equations take the material form of [`super::mass`]:
//! d/dt ∂T/∂Q̇ − ∂T/∂Q = Σ μ·Jᵀ·r̈ over the current quadrature points, with J = ∂r/∂Q at fixed s.
//! [`super::reference`] evaluates the literal Lagrangian instead (quadrature points and weights
//! that move with Q, differentiated by num-dual), and the tests hold the two equal. Neither T nor
//! P depends on time explicitly, so joint work = ΔE + damping holds exactly for the
//! semi-discrete model: no hub term.
//!
//! # As d2 → 0
//!
//! The free part vanishes: its stiffness grows like 1/d2³, its mass like d2, its first frequency
//! like 1/d2², and its static deflection under a tip load like d2³. Below the shortest free length
//! d_min = [`MIN_FREE_FRACTION`]·L2 the elastic coordinates are clamped (the whole link rigid,
//! every node counted as inside the hub); the elements are then laid over the last d_min of the
//! link, where only their mass matters (u = 0). Crossing d_min releases or captures them all at
//! once, a hub event like the paper's, whose energy is booked as hub work; at d_min the static
//! deflection is (d_min/L2)³ = 1e-6 of the full link's under the same tip load, so the impulse is
//! small. This keeps every matrix finite at d2 = 0, where the paper's C_RP path starts and ends.
//!
//! # References
//! Tabarrok, Leech & Kim (1974), J. Franklin Inst. 297, on the axially moving, variable-length
//! beam; Buffinton (1992), J. Dyn. Syst. Meas. Control 114, elastic manipulators with prismatic
//! joints; Theodore & Ghosal (2003), Multibody Syst. Dyn. 9, variable-domain finite elements.

use super::Model;
use super::mass::{Evaluation, for_each_in_pattern};
use crate::ad::{Real, partial, seed};
use crate::beam::quadrature::gauss_legendre_on;
use crate::beam::shape::hermite_of_length;
use crate::beam::stiffness::element_stiffness;
use crate::kinematics::Frame;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_dual::{Dual2, DualSVec};

/// d_min / L2: below this free length the elastic coordinates are clamped (module docs). At
/// d_min the free part's static deflection under a tip load is 1e-6 of the whole link's, and its
/// stiffness is n³·1e6 times that of one element of the full link: finite, and far above any
/// frequency a step resolves, so the implicit integrator treats those modes quasi-statically.
pub const MIN_FREE_FRACTION: f64 = 1e-2;

/// The hub-aligned model's constants.
#[derive(Clone, Debug)]
pub(crate) struct Aligned {
    /// d_min \[m\].
    pub min_free: f64,
    /// EI·K̂: the element stiffness of unit length \[N·m² per m³ …\], from the AD Hessian of the
    /// strain energy ([`element_stiffness`]).
    unit: SMatrix<f64, 4, 4>,
    /// Reference quadrature on the unit element: (η, weight), [`super::LINK2_POINTS`] points.
    points: Vec<(f64, f64)>,
    /// The same on the unit interval for the rigid part inside the hub, 2 points.
    inside: Vec<(f64, f64)>,
}

/// Powers of l in the nodal scaling (w, w′, w, w′) ↦ (1, l, 1, l) of the Hermite functions.
const SLOPE_POWER: [i32; 4] = [0, 1, 0, 1];

impl Aligned {
    pub(crate) fn new(ei: f64, l2: f64) -> Aligned {
        let unit_rule = |k| {
            let (xs, ws) = gauss_legendre_on(k, 1.0);
            xs.into_iter().zip(ws).collect()
        };
        Aligned {
            min_free: MIN_FREE_FRACTION * l2,
            unit: element_stiffness(ei, 1.0),
            points: unit_rule(super::LINK2_POINTS),
            inside: unit_rule(2),
        }
    }

    /// K(l)_ab = EI·K̂_ab·l^{p_a + p_b − 3}, p = (0, 1, 0, 1): the Hermite element stiffness at
    /// length `l` \[m\] by the exact scaling of its shape functions (N2, N4 ∝ l, curvature ∝ 1/l²),
    /// and dK/dl = (p_a + p_b − 3)·K_ab/l. Generic in the scalar (l may carry derivatives).
    pub(crate) fn element_stiffness<D: Real>(&self, l: D) -> ([[D; 4]; 4], [[D; 4]; 4]) {
        let inv = D::from(1.0) / l;
        let mut k = [[D::from(0.0); 4]; 4];
        let mut dk = [[D::from(0.0); 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                let p = SLOPE_POWER[a] + SLOPE_POWER[b] - 3;
                let v = inv.powi(-p) * self.unit[(a, b)];
                k[a][b] = v;
                dk[a][b] = v * inv * p as f64;
            }
        }
        (k, dk)
    }
}

impl Model {
    /// Whether link 2 is hub-aligned (a P joint 2 with `link2.hub = "aligned"` and n ≥ 1).
    pub fn hub_aligned(&self) -> bool {
        self.aligned.is_some()
    }

    /// d_min \[m\]: the shortest free length with elastic coordinates (hub-aligned only).
    pub fn min_free_length(&self) -> Option<f64> {
        self.aligned.as_ref().map(|a| a.min_free)
    }

    fn aligned_data(&self) -> &Aligned {
        self.aligned
            .as_ref()
            .expect("called only on a hub-aligned model")
    }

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
        let u_j = |j: usize| -> ([DualSVec<T, 6>; 4], [Dual2<T>; 4]) {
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
        };
        self.for_each_aligned_point(q[1], |j, s, mu| {
            let (uj, ua) = u_j(j);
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
        for (j, (m6, c6, g6)) in blocks.iter().enumerate() {
            let (idx, k) = if j == 0 {
                ([0, 1, 0, 0, 0, 0], 2)
            } else {
                let o = 2 * j;
                ([0, 1, o, o + 1, o + 2, o + 3], 6)
            };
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
        let (m, c, g) = self.link1_terms(q[0], q1a);
        out.mass[(0, 0)] += m;
        out.coriolis[0] += c;
        out.gravity[0] += g;
    }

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
}

impl Model {
    /// Element j's nodal values (u_{2j−1} … u_{2j+2}) as the hub-aligned kinematics read them:
    /// node 0's (the hub's) as zeros.
    pub(crate) fn aligned_u<T: Copy + From<f64>>(&self, q: &[T], j: usize) -> [T; 4] {
        let o = 2 * j;
        std::array::from_fn(|k| if at_hub(j, k) { T::from(0.0) } else { q[o + k] })
    }
}

/// u̇*: element j's nodal rates at fixed ξ = (s − s_h)/d2 from its values `u` and rates `ud`
/// and the domain's relative stretch rate ρ \[1/s\] ([`Model::aligned_elastic_rows`]): the slopes'
/// u̇_c + u_c·ρ, the displacements' u̇_c, node 0's (the hub's) zero.
pub(crate) fn moving_domain_rates<T: Real>(j: usize, u: &[T; 4], ud: &[T; 4], rate: T) -> [T; 4] {
    std::array::from_fn(|c| {
        if at_hub(j, c) {
            T::from(0.0)
        } else if SLOPE_POWER[c] == 1 {
            ud[c] + u[c] * rate
        } else {
            ud[c]
        }
    })
}

/// The covered domain's stretch at one (d2, ḋ2), from [`Model::aligned_stretch`].
pub(crate) struct Stretch<T> {
    /// K(l), the element stiffness at the current length.
    pub k: [[T; 4]; 4],
    /// ∂K/∂l.
    pub dk: [[T; 4]; 4],
    /// dl/dd2: 1/n above d_min, 0 below.
    pub dl: f64,
    /// g = ∂ln(l)/∂d2 \[1/m\].
    pub g: T,
    /// ρ = g·ḋ2 \[1/s\].
    pub rate: T,
}

/// Whether local coordinate k (0…3) of element j is node 0's, at the hub.
#[inline(always)]
fn at_hub(j: usize, k: usize) -> bool {
    j == 1 && k < 2
}

fn constant6<T: Real>(x: T) -> DualSVec<T, 6> {
    crate::ad::constant::<6, _>(x)
}

/// An element's local state over its coordinates Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}):
/// Q, Q̇ and Q̈ (`j = 0`, the rigid part inside the hub: (q1, q2) only, the rest unused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalState<T> {
    pub q: [T; 6],
    pub v: [T; 6],
    pub a: [T; 6],
}

/// The local coordinates of element j in Q (`j = 0`: q1, q2), and how many there are.
pub(crate) fn local_indices(j: usize) -> ([usize; 6], usize) {
    if j == 0 {
        ([0, 1, 0, 0, 0, 0], 2)
    } else {
        let o = 2 * j;
        ([0, 1, o, o + 1, o + 2, o + 3], 6)
    }
}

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
        let geo = &self.geometry;
        let gv = self.gravity.unwrap_or([0.0, 0.0]);
        let k = if j == 0 { 2 } else { 6 };
        let (q, v) = (&st.q, &st.v);
        // r = o(q1) + X·e1(q1) + w·e2(q1) (a P joint 2: the frame turns with q1 alone), X = q2 +
        // s − L2 the abscissa, w(q2, u) the deflection at fixed s. num-dual differentiates the
        // frame once per element (o, e1, e2 and their first and second derivatives in q1) and the
        // shape functions of the current length per point (w_q2 = ∂w/∂q2 at fixed s; ẇ and the
        // velocity-product ẅ_c along Q̇); J and a_c follow by the product rule:
        // J = [o′ + X·e1′ + w·e2′, e1 + w_q2·e2, N_m·e2],
        // a_c = (o″ + X·e1″ + w·e2″)·q̇1² + 2·(q̇2·e1′ + ẇ·e2′)·q̇1 + ẅ_c·e2.
        let f = geo.link2_frame(Dual2::new(q[0], T::from(1.0), zero), Dual2::from_re(q[1]));
        let parts = |d: &Dual2<T>| [d.re, d.v1, d.v2];
        let (o, c, sn) = (
            [parts(&f.origin[0]), parts(&f.origin[1])],
            parts(&f.cos),
            parts(&f.sin),
        );
        // e1 = (cos, sin), e2 = (−sin, cos), each with its derivatives 0, 1, 2 in q1.
        let e1 = |i: usize| [c[i], sn[i]];
        let e2 = |i: usize| [-sn[i], c[i]];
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
        let d_dual = self.covered_length(q2d);
        let q2a = Dual2::new(q[1], v[1], zero);
        let d_a = self.covered_length(q2a);
        let (v1, v2) = (v[0], v[1]);
        // x for the joint rows (0) and the elastic rows (1).
        let x: [[T; 6]; 2] = std::array::from_fn(|elastic_row| {
            std::array::from_fn(|c| {
                let a = super::mass::mass_damping(alpha, joints, elastic_row == 1, c);
                if c < k { st.a[c] + v[c] * a } else { zero }
            })
        });
        let same = joints || alpha == 0.0;
        let mut e = [zero; 6];
        let n = self.elements as f64;
        let mut point = |s: T, mu: T| {
            let xa = q[1] + s - geo.l2;
            // w, w_q2, N_m, ẇ, ẅ_c (all zero inside the hub)
            let (w, wq2, nn, wd, wdd) = if j == 0 {
                (zero, zero, [zero; 4], zero, zero)
            } else {
                let l = d_dual / n;
                let xl = num_dual::Dual::from_re(s) - geo.l2 + d_dual - l * (j - 1) as f64;
                let nd = hermite_of_length(xl, l);
                // (node 0's columns, at the hub, stay zero)
                let nn: [T; 4] =
                    std::array::from_fn(|m| if at_hub(j, m) { zero } else { nd[m].re });
                let mut wq2 = zero;
                for m in 0..4 {
                    wq2 += nd[m].eps * u[m];
                }
                let la = d_a / n;
                let xla = Dual2::from_re(s) - geo.l2 + d_a - la * (j - 1) as f64;
                let na = hermite_of_length(xla, la);
                let wa = na[0] * ua[0] + na[1] * ua[1] + na[2] * ua[2] + na[3] * ua[3];
                (wa.re, wq2, nn, wa.v1, wa.v2)
            };
            let mut jac = [[zero; 6]; 2];
            let mut ac = [zero; 2];
            for cc in 0..2 {
                jac[cc][0] = o[cc][1] + e1(1)[cc] * xa + e2(1)[cc] * w;
                jac[cc][1] = e1(0)[cc] + e2(0)[cc] * wq2;
                for m in 0..4 {
                    jac[cc][2 + m] = e2(0)[cc] * nn[m];
                }
                ac[cc] = (o[cc][2] + e1(2)[cc] * xa + e2(2)[cc] * w) * v1 * v1
                    + (e1(1)[cc] * v2 + e2(1)[cc] * wd) * v1 * 2.0
                    + e2(0)[cc] * wdd;
            }
            let ra = [ac[0], ac[1]];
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
            let stretch = self.aligned_stretch(q[1], v[1]);
            let u: [T; 4] = std::array::from_fn(|c| q[2 + c]);
            let ud: [T; 4] = std::array::from_fn(|c| v[2 + c]);
            let (rows, d2_row) = self.aligned_elastic_rows(j, &stretch, &u, &ud, beta);
            for r in 0..4 {
                e[2 + r] += rows[r];
            }
            e[1] += d2_row;
        }
        e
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
        let a1 = super::mass::mass_damping(damping.0, damping.2, false, 0);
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
        let a1 = super::mass::mass_damping(damping.0, damping.2, false, 0);
        let r0 = m * (lift1(acc[0], wa) + lift1(v[0], wv) * a1) + c - g;
        out[(0, 0)] += r0.eps;
    }
}

impl Model {
    /// (T, T_e, uᵀK(d2)u, u̇*ᵀK(d2)u̇*) of the hub-aligned model \[J, J, J, J/s²\] at (`q`, `v`),
    /// u̇* the nodal rates at fixed ξ ([`moving_domain_rates`], whose β-form is the damping's
    /// dissipation rate): T the
    /// kinetic energy ½Σμ|ṙ|² (link 1 included), ṙ the num-dual derivative of each point's
    /// position along Q̇ (T_e: along the elastic rates alone, the part α·M damps when
    /// `damping.joints = false`), and the elastic quadratic forms element by element. For the
    /// energy bookkeeping of the forward runs: no matrix is formed.
    pub(crate) fn aligned_energies(&self, q: &[f64], v: &[f64]) -> [f64; 4] {
        type D2 = DualSVec<f64, 2>;
        let geo = &self.geometry;
        let lift = |i: usize| {
            let e = SVector::<f64, 2>::new(v[i], if i >= 2 { v[i] } else { 0.0 });
            D2::new(q[i], num_dual::Derivative::some(e))
        };
        let rates = |r: [D2; 2], k: usize| {
            let d = |x: &D2| x.eps.0.as_ref().map_or(0.0, |e| e[k]);
            d(&r[0]).powi(2) + d(&r[1]).powi(2)
        };
        let (mut t, mut te) = (0.0, 0.0);
        let mut add = |r: [D2; 2], mu: f64| {
            t += 0.5 * mu * rates(r, 0);
            te += 0.5 * mu * rates(r, 1);
        };
        let q1 = lift(0);
        if self.m1 > 0.0 {
            for &(sigma, w) in &self.quad1 {
                add(geo.link1_point(q1, sigma), self.m1 / geo.l1 * w);
            }
        }
        let q2 = lift(1);
        let frame = geo.link2_frame(q1, q2);
        let n = self.elements;
        let us: Vec<[D2; 4]> = (0..=n)
            .map(|j| {
                std::array::from_fn(|c| {
                    if j == 0 || at_hub(j, c) {
                        D2::from(0.0)
                    } else {
                        lift(2 * j + c)
                    }
                })
            })
            .collect();
        self.for_each_aligned_point(q[1], |j, s, mu| {
            let r = if j == 0 {
                frame.to_base(q2 + (s - geo.l2), D2::from(0.0))
            } else {
                self.aligned_point(&frame, q2, j, D2::from(s), &us[j])
            };
            add(r, mu);
        });
        let st = self.aligned_stretch(q[1], v[1]);
        let k = st.k;
        let (mut qkq, mut vkv) = (0.0, 0.0);
        for j in 1..=n {
            let u = self.aligned_u(q, j);
            let ud = moving_domain_rates(j, &u, &self.aligned_u(v, j), st.rate);
            for a in 0..4 {
                for b in 0..4 {
                    qkq += u[a] * k[a][b] * u[b];
                    vkv += ud[a] * k[a][b] * ud[b];
                }
            }
        }
        [t, te, qkq, vkv]
    }
}
