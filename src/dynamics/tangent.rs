//! The tangent of the equations of motion in one pass: M = ∂r/∂Q̈, R_Q = ∂r/∂Q and R_V = ∂r/∂Q̇
//! of the residual r of paper eq. 2 ([`super`]), from second- and third-order num-dual
//! derivatives of the point kinematics.
//!
//! At a quadrature point of mass μ with base position r(Q) over the element's local coordinates
//! Q_jg (J = ∂r/∂Q_jg, H_k the Hessian of component k), the element's rows are
//! e = μ·Jᵀ·ρ, ρ = J·x + a_c − g, x = Q̈ + α·Q̇, a_c = (Q̇ᵀ·H_k·Q̇)_k (`Model::element_forces`;
//! x differs between the joint and the elastic rows when `damping.joints` is false). Hence
//!
//! - ∂e_r/∂Q̈_m = μ·Σ_k J_kr·J_km (M, paper eq. 9);
//! - ∂e_r/∂Q̇_m = μ·Σ_k J_kr·(2·(H_k·Q̇)_m + α_m·J_km);
//! - ∂e_r/∂Q_m = μ·Σ_k (H_k,rm·ρ_k + J_kr·((H_k·x)_m + ∂a_c,k/∂Q_m)),
//!
//! plus K and β·K from the linear terms.
//!
//! The point's position depends on Q_jg only through y = (q1, q2, w), w = N(s)·u its
//! deflection: a linear map y = L·Q_jg, L = diag(1, 1, N). So the duals run over y's three
//! variables, and J, H, H·Q̇ and ∂a_c/∂Q follow by the chain rule (`PointDerivatives`):
//! ∂/∂Q_m = n_m·∂/∂y_ι(m), ι = (0, 1, 2, 2, 2, 2), n = (1, 1, N_1 … N_4); the formulas above
//! are formed on y (3 × 3) and spread by n_r·n_m. H (and J) come from a second-order dual
//! vector over y ([`Dual2SVec64`]) through the kinematics; a_c, H·ẏ and the third-derivative
//! term ∂a_c/∂y from a first-order dual vector over y of second-order duals along ẏ = L·Q̇
//! (`DualSVec<Dual2_64, 3>`: its real part carries (r, ṙ, a_c), its derivatives their
//! gradients). No nested dual vectors. All three matrices come from one evaluation of about
//! 92 k instructions on C_PR (n = 5, callgrind over the 8 800 evaluations of a 1 + 1
//! iteration horizon solve; 269 k with duals over the six local coordinates, 2026-12-18).
//! `tests/model/` holds all three against num-dual through the residual column by column,
//! and their combination against central differences. The residual's kernel uses the same
//! reduction, but is itself held against the literal reference (`model::reference`: hyper-dual
//! Hessians of the kinetic energy over all coordinates, no reduction). A wrong shape-function
//! weight in the spreading fails all three tests.
//!
//! With geometric stiffening (M dense through the foreshortening) the tangent is formed column
//! by column instead ([`Model::residual_jacobian_by_columns`]).

use crate::beam::shape::deflection;
use crate::kinematics::Frame;
use crate::model::Model;
use crate::model::mass::{Evaluation, IOTA, for_each_in_pattern, mass_damping, spread_weights};
use nalgebra::{DMatrix, SMatrix, SVector};
use num_dual::{Derivative, Dual2, Dual2_64, Dual2SVec64, DualSVec};

use super::JacobianWeights;

/// Second-order dual vector over the point's three kinematic variables y = (q1, q2, w).
type H3 = Dual2SVec64<3>;
/// First-order dual vector over y of second-order duals along ẏ.
type T3 = DualSVec<Dual2_64, 3>;
/// M, R_Q, R_V on all 2n + 4 rows and columns (entries outside M's pattern stay zero).
#[derive(Clone, Debug)]
pub struct Tangent {
    /// M = ∂r/∂Q̈ \[kg, kg·m, kg·m²\].
    pub mass: DMatrix<f64>,
    /// R_Q = ∂r/∂Q.
    pub rq: DMatrix<f64>,
    /// R_V = ∂r/∂Q̇.
    pub rv: DMatrix<f64>,
}

impl Tangent {
    /// Zeroed storage for `dofs` coordinates.
    pub fn zeros(dofs: usize) -> Tangent {
        Tangent {
            mass: DMatrix::zeros(dofs, dofs),
            rq: DMatrix::zeros(dofs, dofs),
            rv: DMatrix::zeros(dofs, dofs),
        }
    }
}

/// One element's (or link 1's) local blocks of M, R_Q, R_V.
struct Blocks {
    m: SMatrix<f64, 6, 6>,
    rq: SMatrix<f64, 6, 6>,
    rv: SMatrix<f64, 6, 6>,
}

impl Blocks {
    fn zeros() -> Blocks {
        Blocks {
            m: SMatrix::zeros(),
            rq: SMatrix::zeros(),
            rv: SMatrix::zeros(),
        }
    }
}

/// The local state of an element: x = Q̈ + α·Q̇ for the joint rows (0) and the elastic rows
/// (1), the α of each column for either, and k, the local coordinates in use.
struct LocalState {
    x: [[f64; 6]; 2],
    alpha: [[f64; 6]; 2],
    k: usize,
}

fn h_seed(x: f64, i: usize) -> H3 {
    H3::from_re(x).derivative(i)
}

fn t_seed(x: f64, rate: f64, i: usize) -> T3 {
    let e = SVector::<Dual2_64, 3>::from_fn(|r, _| Dual2::from_re(if r == i { 1.0 } else { 0.0 }));
    T3::new(Dual2::new(x, rate, 0.0), Derivative::some(e))
}

/// A point's kinematic derivatives over its three kinematic variables y = (q1, q2, w), per base
/// component c: J_c = ∂r_c/∂y, H_c = ∂²r_c/∂y², a_c = ẏᵀ·H_c·ẏ, H_c·ẏ and ∂a_c/∂y; and
/// n = (1, 1, N_1 … N_4), the map's entries, so that ∂/∂Q_m = n_m·∂/∂y_ι(m) on the element's
/// local coordinates Q_jg (the chain rule through the linear map y = L·Q_jg,
/// L = diag(1, 1, N), N the shape functions at the point; ẏ = L·Q̇).
struct PointDerivatives {
    jac: [[f64; 3]; 2],
    hess: [[[f64; 3]; 3]; 2],
    ac: [f64; 2],
    hv: [[f64; 3]; 2],
    dac: [[f64; 3]; 2],
    n: [f64; 6],
}

impl PointDerivatives {
    /// From the point's second-order duals `rh` over y and first-order duals over y of
    /// second-order duals along ẏ `rt`, at shape functions `nn`.
    fn new(rh: &[H3; 2], rt: &[T3; 2], nn: &[f64; 4]) -> PointDerivatives {
        let mut d = PointDerivatives {
            jac: [[0.0; 3]; 2],
            hess: [[[0.0; 3]; 3]; 2],
            ac: [0.0; 2],
            hv: [[0.0; 3]; 2],
            dac: [[0.0; 3]; 2],
            n: spread_weights(nn),
        };
        for c in 0..2 {
            if let Some(v1) = &rh[c].v1.0 {
                d.jac[c] = std::array::from_fn(|a| v1[a]);
            }
            if let Some(v2) = &rh[c].v2.0 {
                d.hess[c] = std::array::from_fn(|a| std::array::from_fn(|b| v2[(a, b)]));
            }
            d.ac[c] = rt[c].re.v2;
            if let Some(e) = &rt[c].eps.0 {
                d.hv[c] = std::array::from_fn(|a| e[a].v1);
                d.dac[c] = std::array::from_fn(|a| e[a].v2);
            }
        }
        d
    }
}

/// One point's μ-weighted contribution (the formulas of the module docs) to `b`. Each formula
/// is formed on y (3 × 3) and spread to the local coordinates by n_r·n_m: with y_x = L·x,
/// ρ_c = J_c·y_x + a_c − g_c and, for the rows a = ι(r) and columns b = ι(m),
///
/// - M: Σ_c J_ca·J_cb;
/// - R_Q: Σ_c (H_c,ab·ρ_c + J_ca·((H_c·y_x)_b + ∂a_c/∂y_b));
/// - R_V: Σ_c J_ca·(2·(H_c·ẏ)_b + α_b·J_cb).
#[inline(always)]
fn add_point(d: &PointDerivatives, mu: f64, g: [f64; 2], ls: &LocalState, b: &mut Blocks) {
    let k = ls.k;
    let n = &d.n;
    for tau in 0..2 {
        let rows = if tau == 0 { 0..k.min(2) } else { 2..k };
        if rows.is_empty() {
            continue;
        }
        let x = &ls.x[tau];
        let al = &ls.alpha[tau];
        // y_x = L·x on the local coordinates in use (x is zero beyond k).
        let mut yx = [0.0; 3];
        for l in 0..k {
            yx[IOTA[l]] += n[l] * x[l];
        }
        let cols = if k > 2 { 3 } else { k };
        // y's rows for these rows; α of y column b is that of local column b (α depends on the
        // column only through joint or elastic, and local columns 0, 1, 2 are y's 0, 1, 2).
        let a_rows = IOTA[rows.start]..IOTA[rows.end - 1] + 1;
        let (mut m3, mut q3, mut v3) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [[0.0; 3]; 3]);
        for c in 0..2 {
            let (j, h) = (&d.jac[c], &d.hess[c]);
            let mut rho = d.ac[c] - g[c];
            let mut hy = [0.0; 3];
            for a in 0..cols {
                rho += j[a] * yx[a];
                for bb in 0..cols {
                    hy[a] += h[a][bb] * yx[bb];
                }
            }
            for a in a_rows.clone() {
                for bb in 0..cols {
                    m3[a][bb] += j[a] * j[bb];
                    q3[a][bb] += h[a][bb] * rho + j[a] * (hy[bb] + d.dac[c][bb]);
                    v3[a][bb] += j[a] * (2.0 * d.hv[c][bb] + al[bb] * j[bb]);
                }
            }
        }
        for r in rows {
            let a = IOTA[r];
            for m in 0..k {
                let bb = IOTA[m];
                let s = mu * n[r] * n[m];
                b.m[(r, m)] += s * m3[a][bb];
                b.rq[(r, m)] += s * q3[a][bb];
                b.rv[(r, m)] += s * v3[a][bb];
            }
        }
    }
}

impl Model {
    /// [`Model::residual_tangent`] for the node-clamped link 2.
    pub(crate) fn clamped_residual_tangent(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        out: &mut Tangent,
    ) {
        if self.geometric_stiffening() {
            let w = |q, v, a| JacobianWeights { q, v, a };
            self.residual_jacobian_by_columns(q, v, acc, w(1.0, 0.0, 0.0), &mut out.rq);
            self.residual_jacobian_by_columns(q, v, acc, w(0.0, 1.0, 0.0), &mut out.rv);
            let mut work = Evaluation::<f64>::zeros(self.dofs());
            self.evaluate_into(q, v, &mut work);
            out.mass.copy_from(&work.mass);
            return;
        }
        let n = self.dofs();
        for_each_in_pattern(n, |i, c| {
            out.mass[(i, c)] = 0.0;
            out.rq[(i, c)] = 0.0;
            out.rv[(i, c)] = 0.0;
        });
        self.tangent_entries(q, v, acc, |i, c, m, rq, rv| {
            out.mass[(i, c)] += m;
            out.rq[(i, c)] += rq;
            out.rv[(i, c)] += rv;
        });
    }

    /// Calls `f(i, c, M_ic, R_Q,ic, R_V,ic)` with every element's, link 1's and the linear
    /// terms' contributions (several calls per entry; no geometric stiffening).
    pub(crate) fn tangent_entries(
        &self,
        q: &[f64],
        v: &[f64],
        acc: &[f64],
        mut f: impl FnMut(usize, usize, f64, f64, f64),
    ) {
        let geo = &self.geometry;
        let g = self.gravity.unwrap_or([0.0, 0.0]);
        let (alpha, beta, joints) = self.damping_terms();
        // The damping's α per local column, for the joint rows (0) and the elastic rows (1):
        // the same for every element.
        let al: [[f64; 6]; 2] = std::array::from_fn(|tau| {
            std::array::from_fn(|c| mass_damping(alpha, joints, tau == 1, c))
        });
        let local_state = |idx: &[usize; 6], k: usize| {
            let lv: [f64; 6] = std::array::from_fn(|c| if c < k { v[idx[c]] } else { 0.0 });
            let la: [f64; 6] = std::array::from_fn(|c| if c < k { acc[idx[c]] } else { 0.0 });
            LocalState {
                x: std::array::from_fn(|tau| std::array::from_fn(|c| la[c] + al[tau][c] * lv[c])),
                alpha: al,
                k,
            }
        };
        let mut emit = |b: &Blocks, idx: &[usize; 6], k: usize| {
            for r in 0..k {
                for c in 0..k {
                    f(idx[r], idx[c], b.m[(r, c)], b.rq[(r, c)], b.rv[(r, c)]);
                }
            }
        };
        // Link 2, element by element.
        let fh = geo.link2_frame(h_seed(q[0], 0), h_seed(q[1], 1));
        let ft = geo.link2_frame(t_seed(q[0], v[0], 0), t_seed(q[1], v[1], 1));
        let (q2h, q2t) = (h_seed(q[1], 1), t_seed(q[1], v[1], 1));
        let elastic = self.elements > 0;
        let k = if elastic { 6 } else { 2 };
        for j in 1..=self.elements.max(1) {
            let o = 2 * j;
            let idx = [0, 1, o, o + 1, o + 2, o + 3];
            let ls = local_state(&idx, k);
            let b = self.element_tangent(j, (q, v), (&fh, &ft, q2h, q2t), g, &ls);
            emit(&b, &idx, k);
        }
        // Link 1, on q1 alone.
        if self.m1 > 0.0 {
            let idx = [0; 6];
            let ls = local_state(&idx, 1);
            emit(&self.link1_tangent(q[0], v[0], g, &ls), &idx, 1);
        }
        // The linear terms K·Q + β·K·Q̇.
        let stiffness = &self.stiffness;
        for_each_in_pattern(self.dofs(), |i, c| {
            let kic = stiffness[(i, c)];
            if kic != 0.0 {
                f(i, c, 0.0, kic, beta * kic);
            }
        });
    }

    /// Element j's (M, R_Q, R_V) blocks over its six local coordinates at (`q`, `v`), from the
    /// frame of link 2 seeded as hyper-duals (`fh`, `q2h`) and as duals along Q̇ (`ft`, `q2t`),
    /// gravity `g` \[m/s²\] and the element's local state `ls`.
    fn element_tangent(
        &self,
        j: usize,
        (q, v): (&[f64], &[f64]),
        (fh, ft, q2h, q2t): (&Frame<H3>, &Frame<T3>, H3, T3),
        g: [f64; 2],
        ls: &LocalState,
    ) -> Blocks {
        let geo = &self.geometry;
        let o = 2 * j;
        // The local elastic coordinates and rates (zero on a rigid link 2).
        let (uq, uv): ([f64; 4], [f64; 4]) = if self.elements > 0 {
            (
                std::array::from_fn(|c| q[o + c]),
                std::array::from_fn(|c| v[o + c]),
            )
        } else {
            ([0.0; 4], [0.0; 4])
        };
        let mut b = Blocks::zeros();
        self.for_each_mass_point(j, |s, nn, mu| {
            let (w, wd) = (deflection(nn, &uq), deflection(nn, &uv));
            let rh = geo.link2_point(fh, q2h, s, h_seed(w, 2));
            let rt = geo.link2_point(ft, q2t, s, t_seed(w, wd, 2));
            add_point(&PointDerivatives::new(&rh, &rt, nn), mu, g, ls, &mut b);
        });
        b
    }

    /// Link 1's (M, R_Q, R_V) block on q1 alone at (`q1`, `v1`), gravity `g` \[m/s²\].
    fn link1_tangent(&self, q1: f64, v1: f64, g: [f64; 2], ls: &LocalState) -> Blocks {
        let geo = &self.geometry;
        let mut b = Blocks::zeros();
        let (q1h, q1t) = (h_seed(q1, 0), t_seed(q1, v1, 0));
        for &(sigma, w) in &self.quad1 {
            let mu = self.m1 / geo.l1 * w;
            let rh = geo.link1_point(q1h, sigma);
            let rt = geo.link1_point(q1t, sigma);
            add_point(
                &PointDerivatives::new(&rh, &rt, &[0.0; 4]),
                mu,
                g,
                ls,
                &mut b,
            );
        }
        b
    }
}
