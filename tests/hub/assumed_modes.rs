//! An independent model of a robot with a P joint 2 and a sliding flexible link 2 (SPEC §1,
//! `link2.hub = "aligned"`), built from the equations alone and sharing no code with flexlink:
//! assumed modes on the moving domain instead of finite elements, its own kinematics written out
//! by hand, its own quadrature, the literal Lagrangian differentiated by num-dual, and an explicit
//! Dormand–Prince integrator.
//!
//! Coordinates x = (q1, d2, a_1 … a_m). The free part of link 2, material s ∈ \[L2 − d2, L2\], has
//! the deflection w = Σ φ_i(η)·a_i on η = (s − L2 + d2)/d2 ∈ \[0, 1\] with φ_i(0) = φ_i′(0) = 0
//! and φ_i″(η) = P_{i−1}(2η − 1) (Legendre): the stiffness Gram matrix ∫φ_i″φ_j″dη =
//! δ_ij/(2i − 1) is diagonal. The part inside the hub is straight. The kinetic energy is the
//! material's, T = ½∫₀^{L2} m2·|ṙ(s)|² ds + ½·mt·|χ̇|² + T1 with ṙ at fixed s, evaluated exactly
//! (Gauss in η on the free part, Gauss in s inside), so T(x, ẋ) = ½ẋᵀM(x)ẋ and Lagrange's
//! equations read M·ẍ + Ṁ·ẋ − ½∇ₓ(ẋᵀMẋ) + ∇ₓP + D·ẋ = F, with
//! P = ½·EI/d2³·Σ a_i²/(2i − 1) and D = α·M + β·(EI/d2³)·diag(0, 0, 1/(2i − 1)): β·K on the
//! rates ȧ of the moving domain's coordinates, no d2 row or column (SPEC §1, damping); with
//! `joints = false` α·M acts on the modes' block alone, on ȧ.

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum};

/// The one scalar of this model: a dual number (a plain value has eps = 0).
type D = Dual64;
use ode_solvers::{DVector as OdeVector, Dopri5, System};

/// Joint 1's kind: R (θ1 about O) or P (d1 along the base Y axis, link 1 at α0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Joint1 {
    Revolute,
    Prismatic { alpha0: f64 },
}

/// A two-link robot with a P joint 2 (axis X2 at β0 to link 1) and m assumed modes on link 2.
#[derive(Clone, Debug)]
pub struct ModesModel {
    pub joint1: Joint1,
    pub beta0: f64,
    pub l1: f64,
    pub m1: f64,
    pub l2: f64,
    pub m2: f64,
    pub ei: f64,
    pub mt: f64,
    pub alpha: f64,
    pub beta: f64,
    /// α·M over all coordinates (true) or on the modes' block alone (`damping.joints = false`).
    pub joints: bool,
    /// Free part: (η, weight, φ_i(η), φ_i′(η)).
    free: Vec<(f64, f64, Vec<f64>, Vec<f64>)>,
    /// φ_i(1), the tip.
    tip: Vec<f64>,
    /// Inside the hub: (ζ, weight) on \[0, 1\].
    inside: Vec<(f64, f64)>,
    pub modes: usize,
}

/// Gauss–Legendre nodes and weights on \[0, 1\] (Newton on P_k from Chebyshev guesses).
pub fn gauss(k: usize) -> Vec<(f64, f64)> {
    (0..k)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (k as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, d) = legendre(k, x);
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let dp = legendre(k, x).1;
            (0.5 * (x + 1.0), 1.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// (P_k(x), P_k′(x)) by the three-term recurrence.
fn legendre(k: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if k == 0 {
        return (1.0, 0.0);
    }
    for j in 2..=k {
        let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, k as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// (φ_i(η), φ_i′(η)) for i = 1…m: φ_i′(η) = ∫₀^η P_{i−1}(2t − 1)dt, φ_i(η) = ∫₀^η (η − t)·P_{i−1}(2t − 1)dt,
/// by Gauss quadrature exact for these polynomials.
fn shapes(m: usize, eta: f64, rule: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>) {
    let mut phi = vec![0.0; m];
    let mut dphi = vec![0.0; m];
    for &(tau, w) in rule {
        let t = eta * tau;
        for i in 0..m {
            let p = legendre(i, 2.0 * t - 1.0).0;
            dphi[i] += eta * w * p;
            phi[i] += eta * w * (eta - t) * p;
        }
    }
    (phi, dphi)
}

impl ModesModel {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        joint1: Joint1,
        (l1, m1): (f64, f64),
        (l2, m2, ei): (f64, f64, f64),
        mt: f64,
        (alpha, beta): (f64, f64),
        modes: usize,
    ) -> ModesModel {
        let exact = gauss(modes + 4);
        let free = gauss(modes + 4)
            .into_iter()
            .map(|(eta, w)| {
                let (p, dp) = shapes(modes, eta, &exact);
                (eta, w, p, dp)
            })
            .collect();
        ModesModel {
            joint1,
            beta0: 0.0,
            l1,
            m1,
            l2,
            m2,
            ei,
            mt,
            alpha,
            beta,
            joints: true,
            free,
            tip: shapes(modes, 1.0, &exact).0,
            inside: gauss(2),
            modes,
        }
    }

    pub fn dofs(&self) -> usize {
        2 + self.modes
    }

    /// (O1, ∂O1/∂q1, φ, ∂φ/∂q1): link 1's end and frame 2's angle.
    fn frame(&self, q1: D) -> ([D; 2], [D; 2], D, f64) {
        match self.joint1 {
            Joint1::Revolute => {
                let (s, c) = (q1.sin(), q1.cos());
                (
                    [c * self.l1, s * self.l1],
                    [-s * self.l1, c * self.l1],
                    q1 + self.beta0,
                    1.0,
                )
            }
            Joint1::Prismatic { alpha0 } => (
                [D::from(self.l1 * alpha0.cos()), q1 + self.l1 * alpha0.sin()],
                [D::from(0.0), D::from(1.0)],
                D::from(alpha0 + self.beta0),
                0.0,
            ),
        }
    }

    /// Calls `f(μ, J)` for every mass point, J = ∂r/∂x at fixed material s (2 × (2 + m)).
    fn for_each_point(&self, x: &[D], mut f: impl FnMut(D, &[Vec<D>; 2])) {
        let m = self.modes;
        let (q1, d2) = (x[0], x[1]);
        let (_, do1, phi, dphi) = self.frame(q1);
        let (e1, e2) = ([phi.cos(), phi.sin()], [-phi.sin(), phi.cos()]);
        let zero = D::from(0.0);
        let mut jac = [vec![zero; m + 2], vec![zero; m + 2]];
        // inside the hub: X = −(L2 − d2)·(1 − ζ), w = 0
        let inside = -d2 + self.l2;
        for &(zeta, w) in &self.inside {
            let xa = -inside * (1.0 - zeta);
            for c in 0..2 {
                jac[c][0] = do1[c] + e2[c] * xa * dphi;
                jac[c][1] = e1[c];
                for i in 0..m {
                    jac[c][2 + i] = zero;
                }
            }
            f(inside * (self.m2 * w), &jac);
        }
        // the free part: X = η·d2, w = Σ φ_i(η)·a_i, ∂w/∂d2|_s = Σ φ_i′(η)·a_i·(1 − η)/d2
        let mut point = |eta: f64, phis: &[f64], dphis: &[f64], mu: D| {
            let mut wv = zero;
            let mut wd = zero;
            for i in 0..m {
                wv += x[2 + i] * phis[i];
                wd += x[2 + i] * dphis[i];
            }
            let wd2 = wd * (1.0 - eta) / d2;
            let xa = d2 * eta;
            for c in 0..2 {
                jac[c][0] = do1[c] + (e2[c] * xa - e1[c] * wv) * dphi;
                jac[c][1] = e1[c] + e2[c] * wd2;
                for i in 0..m {
                    jac[c][2 + i] = e2[c] * phis[i];
                }
            }
            f(mu, &jac);
        };
        for (eta, w, phis, dphis) in &self.free {
            point(*eta, phis, dphis, d2 * (self.m2 * w));
        }
        // the payload at η = 1 (the (1 − η) factor makes ∂w/∂d2 zero there)
        point(1.0, &self.tip, &vec![0.0; m], D::from(self.mt));
    }

    /// M(x) = ∂²T/∂ẋ².
    pub fn mass_dual(&self, x: &[D]) -> DMatrix<D> {
        let n = self.dofs();
        let mut out = DMatrix::from_element(n, n, D::from(0.0));
        self.for_each_point(x, |mu, jac| {
            for r in 0..n {
                for c in 0..n {
                    out[(r, c)] += mu * (jac[0][r] * jac[0][c] + jac[1][r] * jac[1][c]);
                }
            }
        });
        out[(0, 0)] += match self.joint1 {
            Joint1::Revolute => self.m1 * self.l1 * self.l1 / 3.0,
            Joint1::Prismatic { .. } => self.m1,
        };
        out
    }

    /// M(x) at a plain x.
    pub fn mass(&self, x: &[f64]) -> DMatrix<f64> {
        let xd: Vec<D> = x.iter().map(|&v| D::from(v)).collect();
        self.mass_dual(&xd).map(|e| e.re)
    }

    /// EI/d2³ times the diagonal Gram matrix 1/(2i − 1): the modal stiffness.
    fn modal_stiffness(&self, d2: f64) -> Vec<f64> {
        (1..=self.modes)
            .map(|i| self.ei / d2.powi(3) / (2 * i - 1) as f64)
            .collect()
    }

    /// P = ½·Σ k_i·a_i² \[J\].
    pub fn strain_energy(&self, x: &[f64]) -> f64 {
        let k = self.modal_stiffness(x[1]);
        0.5 * (0..self.modes)
            .map(|i| k[i] * x[2 + i] * x[2 + i])
            .sum::<f64>()
    }

    /// E = ½ẋᵀMẋ + P \[J\].
    pub fn energy(&self, x: &[f64], v: &[f64]) -> f64 {
        let m = self.mass(x);
        let v = DVector::from_column_slice(v);
        0.5 * v.dot(&(&m * &v)) + self.strain_energy(x)
    }

    /// ẋᵀDẋ \[W\].
    pub fn dissipation_rate(&self, x: &[f64], v: &[f64]) -> f64 {
        let m = self.mass(x);
        let vv = self.damped_rates(v);
        let k = self.modal_stiffness(x[1]);
        self.alpha * vv.dot(&(&m * &vv))
            + self.beta
                * (0..self.modes)
                    .map(|i| k[i] * v[2 + i] * v[2 + i])
                    .sum::<f64>()
    }

    /// The rates α·M acts on: ẋ, or with `joints = false` ẋ with its joint rates zeroed (α·M's
    /// rows and columns of the joints removed).
    fn damped_rates(&self, v: &[f64]) -> DVector<f64> {
        let mut out = DVector::from_column_slice(v);
        if !self.joints {
            out[0] = 0.0;
            out[1] = 0.0;
        }
        out
    }

    /// ẍ from M·ẍ = F − (Ṁ·ẋ − ½∇ₓ(ẋᵀMẋ)) − ∇ₓP − D·ẋ.
    pub fn acceleration(&self, x: &[f64], v: &[f64], f: [f64; 2]) -> DVector<f64> {
        let n = self.dofs();
        let mut m = DMatrix::zeros(n, n);
        let mut rhs = DVector::zeros(n);
        rhs[0] = f[0];
        rhs[1] = f[1];
        for k in 0..n {
            let xd: Vec<Dual64> = (0..n)
                .map(|i| Dual64::new(x[i], if i == k { 1.0 } else { 0.0 }))
                .collect();
            let md = self.mass_dual(&xd);
            if k == 0 {
                m = md.map(|e| e.re);
            }
            let dm = md.map(|e| e.eps);
            let dmv = &dm * DVector::from_column_slice(v);
            // Ṁ·ẋ = Σ_k ẋ_k·∂M/∂x_k·ẋ, and ½·ẋᵀ·∂M/∂x_k·ẋ
            rhs -= dmv.clone() * v[k];
            rhs[k] += 0.5 * DVector::from_column_slice(v).dot(&dmv);
        }
        let ks = self.modal_stiffness(x[1]);
        let p = self.strain_energy(x);
        rhs[1] += 3.0 * p / x[1];
        let mut fa = (&m * &self.damped_rates(v)) * self.alpha;
        if !self.joints {
            fa[0] = 0.0;
            fa[1] = 0.0;
        }
        rhs -= fa;
        for i in 0..self.modes {
            rhs[2 + i] -= ks[i] * (x[2 + i] + self.beta * v[2 + i]);
        }
        m.cholesky().expect("M positive definite").solve(&rhs)
    }

    /// w_tip = Σ φ_i(1)·a_i \[m\].
    pub fn w_tip(&self, x: &[f64]) -> f64 {
        (0..self.modes).map(|i| self.tip[i] * x[2 + i]).sum()
    }
}

/// One sample of a run of the modes model.
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub q: [f64; 2],
    pub w_tip: f64,
    /// E, joint work and dissipation so far \[J\].
    pub energy: f64,
    pub work: f64,
    pub dissipated: f64,
}

struct Rhs<'a> {
    model: &'a ModesModel,
    force: &'a dyn Fn(f64) -> [f64; 2],
}

/// State (x, ẋ, W, ∫ẋᵀDẋ): the work and the dissipation integrated with the motion.
impl System<f64, OdeVector<f64>> for Rhs<'_> {
    fn system(&self, t: f64, y: &OdeVector<f64>, dy: &mut OdeVector<f64>) {
        let n = self.model.dofs();
        let (x, v) = (&y.as_slice()[..n], &y.as_slice()[n..2 * n]);
        let f = (self.force)(t);
        let a = self.model.acceleration(x, v, f);
        for i in 0..n {
            dy[i] = v[i];
            dy[n + i] = a[i];
        }
        dy[2 * n] = f[0] * v[0] + f[1] * v[1];
        dy[2 * n + 1] = self.model.dissipation_rate(x, v);
    }
}

/// Runs from joints `q0` at rest, the modes at zero, under joint forces `force(t)`, to `t_end`,
/// sampling every `dt`; Dormand–Prince 5(4) at `rtol` (atol = rtol·1e-3).
pub fn run(
    model: &ModesModel,
    force: &dyn Fn(f64) -> [f64; 2],
    q0: [f64; 2],
    t_end: f64,
    dt: f64,
    rtol: f64,
) -> Vec<Sample> {
    let n = model.dofs();
    let mut y = OdeVector::zeros(2 * n + 2);
    y[0] = q0[0];
    y[1] = q0[1];
    // ode_solvers' defaults, with its stiffness heuristic off (the damped top modes decay fast)
    let mut solver = Dopri5::from_param(
        Rhs { model, force },
        0.0,
        t_end,
        dt,
        y,
        rtol,
        rtol * 1e-3,
        0.9,
        0.04,
        0.2,
        10.0,
        t_end,
        0.0,
        10_000_000,
        u32::MAX,
        ode_solvers::dop_shared::OutputType::Dense,
    );
    solver.integrate().expect("Dormand–Prince");
    solver
        .x_out()
        .iter()
        .zip(solver.y_out())
        .map(|(&t, y)| {
            let s = y.as_slice();
            Sample {
                t,
                q: [s[0], s[1]],
                w_tip: model.w_tip(&s[..n]),
                energy: model.energy(&s[..n], &s[n..2 * n]),
                work: s[2 * n],
                dissipated: s[2 * n + 1],
            }
        })
        .collect()
}
