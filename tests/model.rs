//! Properties of the AD-derived model M(Q), C(Q,Q̇)·Q̇, K, D (SPEC §1; paper eqs. 2–20).
//!
//! Every expected value comes from an independent route: the directly evaluated kinetic energy,
//! the literal num-dual Hessian and eq. 3, central finite differences, the textbook consistent
//! beam matrices, or rigid 2-DOF models derived by hand below.

#![allow(clippy::needless_range_loop)] // index loops read as the formulas do

mod common;

use common::*;
use flexlink::dynamics::JacobianWeights;
use flexlink::energy::kinetic_energy;
use flexlink::kinematics::Geometry;
use flexlink::model::Model;
use flexlink::model::mass::Evaluation;
use flexlink::scene::Configuration;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

proptest! {
    #![proptest_config(proptest_config())]

    /// The element-wise nested-dual Newton matrix w_q·∂r/∂Q + w_v·∂r/∂Q̇ + w_a·∂r/∂Q̈ equals
    /// the column-by-column num-dual one to rounding, and both equal central finite differences
    /// of the residual (step 1e-6; the bound allows for its cancellation error).
    #[test]
    fn residual_jacobian_three_routes(c in case_strategy(), acc in prop::collection::vec(-5.0f64..5.0, 16),
                                      wq in 0.0f64..1e-3, wv in 0.0f64..0.1) {
        let m = &c.model;
        let n = m.dofs();
        let acc: Vec<f64> = (0..n).map(|i| acc[i % acc.len()]).collect();
        let w = JacobianWeights { q: wq, v: wv, a: 1.0 };
        let mut fast = DMatrix::zeros(n, n);
        m.residual_jacobian(&c.q, &c.qd, &acc, w, &mut fast);
        let mut cols = DMatrix::zeros(n, n);
        m.residual_jacobian_by_columns(&c.q, &c.qd, &acc, w, &mut cols);
        let scale = cols.abs().max().max(1e-300);
        let e = (&fast - &cols).abs().max() / scale;
        prop_assert!(e <= ROUNDING, "fast vs columns {e:e}");
        let res = |q: &[f64], v: &[f64], a: &[f64]| {
            let mut work = Evaluation::zeros(n);
            let mut r = DVector::zeros(n);
            m.residual_into(q, v, a, [0.3, -0.2], &mut work, &mut r);
            r
        };
        let hstep = 1e-6;
        let mut fd = DMatrix::zeros(n, n);
        for k in 0..n {
            let shift = |x: &[f64], d: f64| { let mut y = x.to_vec(); y[k] += d; y };
            let rp = res(&shift(&c.q, wq * hstep), &shift(&c.qd, wv * hstep), &shift(&acc, hstep));
            let rm = res(&shift(&c.q, -wq * hstep), &shift(&c.qd, -wv * hstep), &shift(&acc, -hstep));
            fd.set_column(k, &((rp - rm) / (2.0 * hstep)));
        }
        // Central differences carry truncation ~1e-12 and cancellation ~ε·|r|/h: the bound is
        // 1e-6 of the matrix's scale plus 100 times that cancellation.
        let rmax = res(&c.q, &c.qd, &acc).abs().max();
        let d = (&fast - &fd).abs().max();
        let bound = 1e-6 * scale + 100.0 * f64::EPSILON * rmax / hstep;
        prop_assert!(d <= bound, "fast vs finite differences {d:e} > {bound:e}");
    }

    /// The one-pass tangent (M, R_Q, R_V from second- and third-order num-dual kinematics,
    /// `dynamics::tangent`) equals, each on its own, num-dual through the residual column by
    /// column (weights (1, 0, 0), (0, 1, 0)) and M of the energy's route, to rounding; with and
    /// without gravity, on every configuration, damping (joints or not) and payload of the
    /// strategy.
    #[test]
    fn tangent_equals_column_derivatives(c in case_strategy(), acc in prop::collection::vec(-5.0f64..5.0, 16),
                                         gravity in prop::option::of((-10.0f64..10.0, -10.0f64..10.0))) {
        let mut m = c.model.clone();
        m.gravity = gravity.map(|(x, y)| [x, y]);
        let n = m.dofs();
        let acc: Vec<f64> = (0..n).map(|i| acc[i % acc.len()]).collect();
        let mut t = flexlink::dynamics::tangent::Tangent::zeros(n);
        m.residual_tangent(&c.q, &c.qd, &acc, &mut t);
        let w = |q, v, a| JacobianWeights { q, v, a };
        for (what, fast, weights) in [("R_Q", &t.rq, w(1.0, 0.0, 0.0)), ("R_V", &t.rv, w(0.0, 1.0, 0.0)), ("M", &t.mass, w(0.0, 0.0, 1.0))] {
            let mut cols = DMatrix::zeros(n, n);
            m.residual_jacobian_by_columns(&c.q, &c.qd, &acc, weights, &mut cols);
            let scale = cols.abs().max().max(1e-300);
            let e = (fast - &cols).abs().max() / scale;
            prop_assert!(e <= ROUNDING, "{what}: tangent vs columns {e:e} (scale {scale:e})");
        }
        let mass = m.mass_matrix(&c.q);
        let e = (&t.mass - &mass).abs().max() / mass.abs().max();
        prop_assert!(e <= ROUNDING, "M: tangent vs evaluate {e:e}");
    }

    /// The residual, formed element by element without assembling M, equals the assembled
    /// eq. 2: M(Q)·Q̈ + C·Q̇ + D·Q̇ + K·Q − G − F from `Model::evaluate`, D = α·M + β·K (α·M on
    /// the elastic block only when `damping.joints = false`), to rounding.
    #[test]
    fn residual_equals_assembled_equations(c in case_strategy(), acc in prop::collection::vec(-5.0f64..5.0, 16)) {
        let m = &c.model;
        let n = m.dofs();
        let acc: Vec<f64> = (0..n).map(|i| acc[i % acc.len()]).collect();
        let f = [0.3, -0.2];
        let mut work = Evaluation::zeros(n);
        let mut r = DVector::zeros(n);
        m.residual_into(&c.q, &c.qd, &acc, f, &mut work, &mut r);
        let e = m.evaluate(&c.q, &c.qd);
        let (alpha, beta, joints) = m.damping.map_or((0.0, 0.0, true), |d| (d.alpha, d.beta, d.joints));
        let mut want = DVector::zeros(n);
        let mut scale = 0.0f64;
        for i in 0..n {
            let mut x = e.coriolis[i] - e.gravity[i] - if i < 2 { f[i] } else { 0.0 };
            scale = scale.max(e.coriolis[i].abs()).max(e.gravity[i].abs());
            for k in 0..n {
                let a = if joints || (i >= 2 && k >= 2) { alpha } else { 0.0 };
                let term = e.mass[(i, k)] * (acc[k] + a * c.qd[k]) + m.stiffness[(i, k)] * (c.q[k] + beta * c.qd[k]);
                x += term;
                scale = scale.max(term.abs());
            }
            want[i] = x;
        }
        let d = (&r - &want).abs().max();
        prop_assert!(d <= ROUNDING * scale.max(1e-300), "{d:e} against a scale {scale:e}");
    }

    /// The fast kinetic energies (T, T_e) of the bookkeeping equal the directly evaluated
    /// energy (higher quadrature), with all rates and with the joint rates zeroed.
    #[test]
    fn fast_kinetic_energies(c in case_strategy()) {
        let (t, te) = c.model.kinetic_energies(&c.q, &c.qd);
        let t_ref = kinetic_energy(&c.model, &c.q, &c.qd, 7);
        let mut qe = c.qd.clone();
        qe[0] = 0.0;
        qe[1] = 0.0;
        let te_ref = kinetic_energy(&c.model, &c.q, &qe, 7);
        let scale = t_ref.abs().max(1e-300);
        prop_assert!((t - t_ref).abs() <= ROUNDING * scale, "T {t} vs {t_ref}");
        prop_assert!((te - te_ref).abs() <= ROUNDING * scale, "T_e {te} vs {te_ref}");
    }

    /// M is symmetric and positive definite on the active coordinates.
    #[test]
    fn mass_symmetric_positive_definite(c in case_strategy()) {
        let m = c.model.mass_matrix(&c.q);
        let asym = (&m - m.transpose()).abs().max();
        prop_assert!(asym <= ROUNDING * m.abs().max(), "asymmetry {asym}");
        let act = c.model.active(c.q[1]).unwrap();
        let ma = DMatrix::from_fn(act.len(), act.len(), |r, k| m[(act[r], act[k])]);
        let eig = ma.clone().symmetric_eigen().eigenvalues;
        prop_assert!(eig.min() > 0.0, "eigenvalues {eig}");
    }

    /// ½ Q̇ᵀ M Q̇ equals the kinetic energy evaluated directly (with a higher quadrature order).
    #[test]
    fn quadratic_form_is_kinetic_energy(c in case_strategy()) {
        let m = c.model.mass_matrix(&c.q);
        let qd = DVector::from_column_slice(&c.qd);
        let t_m = 0.5 * qd.dot(&(&m * &qd));
        let t = kinetic_energy(&c.model, &c.q, &c.qd, 7);
        prop_assert!((t_m - t).abs() <= ROUNDING * t.abs().max(1e-300), "{t_m} vs {t}");
    }

    /// The fast element-wise M and C·Q̇ equal the literal num-dual ∂²T/∂Q̇² and eq. 3.
    #[test]
    fn fast_path_equals_literal_derivatives(c in case_strategy()) {
        let e = c.model.evaluate(&c.q, &c.qd);
        let m_ref = c.model.mass_matrix_reference(&c.q);
        let c_ref = c.model.coriolis_reference(&c.q, &c.qd);
        prop_assert!(rel_err(e.mass.as_slice(), m_ref.as_slice(), 0.0) <= ROUNDING);
        // C·Q̇ can vanish (PP, or q̇ = 0 on u): scale by |M|·|q̇|²·L, its natural size.
        let qd2 = c.qd.iter().map(|x| x * x).sum::<f64>();
        let floor = m_ref.abs().max() * qd2 * (c.model.geometry.l1 + c.model.geometry.l2);
        prop_assert!(rel_err(e.coriolis.as_slice(), c_ref.as_slice(), floor) <= ROUNDING);
    }

    /// Passivity: Q̇ᵀ(C·Q̇) = ½ Q̇ᵀ Ṁ Q̇, Ṁ along Q̇ by a central finite difference of M.
    #[test]
    fn passivity(c in case_strategy()) {
        let h = 1e-5;
        let shifted = |sign: f64| -> Vec<f64> {
            c.q.iter().zip(&c.qd).map(|(q, v)| q + sign * h * v).collect()
        };
        let (qp, qm) = (shifted(1.0), shifted(-1.0));
        // Stay inside one boundary regime for the difference (the clamp moves with d2).
        prop_assume!(c.model.active(qp[1]).ok() == c.model.active(qm[1]).ok());
        let mdot = (c.model.mass_matrix(&qp) - c.model.mass_matrix(&qm)) / (2.0 * h);
        let qd = DVector::from_column_slice(&c.qd);
        let lhs = qd.dot(&c.model.evaluate(&c.q, &c.qd).coriolis);
        let rhs = 0.5 * qd.dot(&(&mdot * &qd));
        // Central difference: truncation O(h²·|M‴|), rounding O(ε|M|/h); scale |M|·|q̇|³.
        let scale = c.model.mass_matrix(&c.q).abs().max() * qd.norm().powi(3).max(1e-12);
        prop_assert!((lhs - rhs).abs() <= 1e-7 * scale, "{lhs} vs {rhs}");
    }

    /// The base's symmetry leaves M unchanged by q1 → q1 + c: rotation about O for an R joint 1
    /// (θ1), translation along the base Y axis for a P joint 1 (d1).
    #[test]
    fn base_symmetry(c in case_strategy(), shift in -6.0f64..6.0) {
        let m0 = c.model.mass_matrix(&c.q);
        let mut q = c.q.clone();
        q[0] += shift;
        let m1 = c.model.mass_matrix(&q);
        prop_assert!(rel_err(m1.as_slice(), m0.as_slice(), 0.0) <= ROUNDING);
    }

    /// The elastic block is the consistent beam mass matrix (eq. 11 as it should read) plus mt
    /// on the tip deflection, whatever the state.
    #[test]
    fn elastic_block_is_consistent_mass(c in case_strategy()) {
        let n = c.model.elements;
        // (With geometric stiffening the block has O(u²) foreshortening terms besides.)
        prop_assume!(n > 0 && !c.model.geometric_stiffening());
        let m = c.model.mass_matrix(&c.q);
        let expected = consistent_mass(&c.model);
        let got = m.view((2, 2), (2 * n + 2, 2 * n + 2)).clone_owned();
        prop_assert!(rel_err(got.as_slice(), expected.as_slice(), 0.0) <= ROUNDING);
    }

    /// At u = 0 the joint block and C·Q̇ equal a 2-DOF rigid model derived by hand.
    #[test]
    fn joint_block_is_hand_derived_rigid_model(c in case_strategy()) {
        let mut q = c.q.clone();
        let mut qd = c.qd.clone();
        for k in 2..q.len() { q[k] = 0.0; qd[k] = 0.0; }
        let e = c.model.evaluate(&q, &qd);
        let (m_hand, c_hand) = rigid_by_hand(&c.model, [q[0], q[1]], [qd[0], qd[1]]);
        let got = e.mass.view((0, 0), (2, 2)).clone_owned();
        prop_assert!(rel_err(got.as_slice(), m_hand.as_slice(), 0.0) <= ROUNDING, "{got} vs {m_hand}");
        let floor = m_hand.abs().max() * (qd[0] * qd[0] + qd[1] * qd[1]);
        prop_assert!(rel_err(&e.coriolis.as_slice()[..2], &c_hand, floor) <= ROUNDING);
    }

    /// D = α M + β K (eq. 4), α only on the elastic block when `damping.joints = false`.
    #[test]
    fn rayleigh_damping(c in case_strategy()) {
        let m = c.model.mass_matrix(&c.q);
        let d = c.model.damping_matrix(&m);
        let expected = match c.model.damping {
            None => DMatrix::zeros(m.nrows(), m.ncols()),
            Some(r) => {
                let mut am = &m * r.alpha;
                if !r.joints {
                    for i in 0..m.nrows() { for k in 0..m.ncols() {
                        if i < 2 || k < 2 { am[(i, k)] = 0.0; }
                    } }
                }
                am + &c.model.stiffness * r.beta
            }
        };
        prop_assert!(rel_err(d.as_slice(), expected.as_slice(), 0.0) <= ROUNDING);
    }
}

/// Textbook consistent mass of a uniform Euler–Bernoulli element, m2·le/420 ×
/// [156, 22le, 54, −13le; 22le, 4le², 13le, −3le²; 54, 13le, 156, −22le; −13le, −3le², −22le, 4le²]
/// (Przemieniecki 1968), assembled, plus mt at u_{2n+1}.
fn consistent_mass(model: &Model) -> DMatrix<f64> {
    let n = model.elements;
    let le = model.element_length();
    let k = model.m2 * le / 420.0;
    let e = [
        [156.0, 22.0 * le, 54.0, -13.0 * le],
        [22.0 * le, 4.0 * le * le, 13.0 * le, -3.0 * le * le],
        [54.0, 13.0 * le, 156.0, -22.0 * le],
        [-13.0 * le, -3.0 * le * le, -22.0 * le, 4.0 * le * le],
    ];
    let mut m = DMatrix::zeros(2 * n + 2, 2 * n + 2);
    for j in 0..n {
        for a in 0..4 {
            for b in 0..4 {
                m[(2 * j + a, 2 * j + b)] += k * e[a][b];
            }
        }
    }
    if let Some(mt) = model.payload {
        m[(2 * n, 2 * n)] += mt;
    }
    m
}

/// K equals the textbook Euler–Bernoulli element stiffness EI/le³ ×
/// [12, 6le, −12, 6le; 6le, 4le², −6le, 2le²; −12, −6le, 12, −6le; 6le, 2le², −6le, 4le²].
#[test]
fn stiffness_is_textbook() {
    for (ei, le) in [(4e3, 0.16), (1.0, 2.0), (7.5e6, 0.01)] {
        let k = flexlink::beam::stiffness::element_stiffness(ei, le);
        let c = ei / le.powi(3);
        let e = [
            [12.0, 6.0 * le, -12.0, 6.0 * le],
            [6.0 * le, 4.0 * le * le, -6.0 * le, 2.0 * le * le],
            [-12.0, -6.0 * le, 12.0, -6.0 * le],
            [6.0 * le, 2.0 * le * le, -6.0 * le, 4.0 * le * le],
        ];
        let want: Vec<f64> = (0..16).map(|i| c * e[i % 4][i / 4]).collect();
        assert!(rel_err(k.as_slice(), &want, 0.0) <= ROUNDING, "{k}");
    }
}

/// Gauss–Legendre rules integrate x^k exactly for k ≤ 2p − 1 and not for k = 2p.
#[test]
fn gauss_legendre_exactness() {
    use flexlink::beam::quadrature::gauss_legendre;
    for p in 1..=8 {
        let (x, w) = gauss_legendre(p);
        for k in 0..=2 * p {
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
            let exact = if k % 2 == 1 {
                0.0
            } else {
                2.0 / (k as f64 + 1.0)
            };
            if k < 2 * p {
                assert!(
                    (got - exact).abs() <= 1e-14,
                    "p={p} k={k}: {got} vs {exact}"
                );
            } else {
                assert!(
                    (got - exact).abs() > 1e-6,
                    "p={p} k={k} should not be exact"
                );
            }
        }
    }
}

/// The tip is the material point s = L2 with its flexural displacement (eq. 7).
#[test]
fn tip_includes_deflection() {
    let geometry = Geometry {
        configuration: Configuration::PR,
        l1: 0.2,
        l2: 0.8,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let model = Model::new(geometry, 2, 0.1, 0.1, 1.0, None, None, None);
    let mut q = vec![0.0; 8];
    q[1] = std::f64::consts::FRAC_PI_2; // link 2 along +Y
    q[6] = 0.01; // tip deflection along +Y2 = −X
    let tip = model.tip(&q);
    assert!(
        (tip[0] - (0.2 - 0.01)).abs() < 1e-15 && (tip[1] - 0.8).abs() < 1e-15,
        "{tip:?}"
    );
}
