//! `dynamics` and `dynamics::tangent`: the residual r(Q, Q̇, Q̈) of eq. 2 formed element by
//! element, its Newton matrix and its one-pass tangent, against num-dual column by column,
//! central finite differences and the assembled equations.

use crate::common::*;
use flexlink::dynamics::JacobianWeights;
use flexlink::model::mass::Evaluation;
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

    /// The residual, formed element by element without assembling M (with geometric stiffening
    /// too, where M is dense), equals the assembled eq. 2: M(Q)·Q̈ + C·Q̇ + D·Q̇ + K·Q − G − F
    /// from `Model::evaluate`, D = α·M + β·K (α·M on the elastic block only when
    /// `damping.joints = false`; `Model::damping_matrix`'s β part for the hub-aligned link 2), to
    /// rounding; with and without gravity.
    #[test]
    fn residual_equals_assembled_equations(c in case_strategy(), acc in prop::collection::vec(-5.0f64..5.0, 16),
                                           gravity in prop::option::of((-10.0f64..10.0, -10.0f64..10.0))) {
        let mut m = c.model.clone();
        m.gravity = gravity.map(|(x, y)| [x, y]);
        let m = &m;
        let n = m.dofs();
        let acc: Vec<f64> = (0..n).map(|i| acc[i % acc.len()]).collect();
        let f = [0.3, -0.2];
        let mut work = Evaluation::zeros(n);
        let mut r = DVector::zeros(n);
        m.residual_into(&c.q, &c.qd, &acc, f, &mut work, &mut r);
        let e = m.evaluate(&c.q, &c.qd);
        let (alpha, joints) = m.damping.map_or((0.0, true), |d| (d.alpha, d.joints));
        let mut want = DVector::zeros(n);
        let mut scale = 0.0f64;
        let k_at = m.stiffness_at(c.q[1]);
        // D·Q̇ − α·M·Q̇: β·K·Q̇, or for the hub-aligned link 2 β·BᵀK·B·Q̇ (β·K on the rates at
        // fixed ξ, with its d2 row and column: `Model::damping_matrix`, assembled apart from the
        // residual's element rows).
        let d_all = m.damping_matrix(&e.mass, &c.q);
        let d_beta = DMatrix::from_fn(n, n, |i, k| {
            let a = if joints || (i >= 2 && k >= 2) { alpha } else { 0.0 };
            d_all[(i, k)] - a * e.mass[(i, k)]
        });
        // The hub-aligned link 2's elastic force has a d2 row, ∂P/∂d2 = ½uᵀ·∂K/∂d2·u (the strain
        // energy of the material flowing through the hub): checked against a central difference
        // of P in d2 (step 1e-4·d2: truncation ~1e-8·|P|/d2, rounding ~1e-12·|P|/d2).
        let mut fd_row = None;
        if m.hub_aligned() {
            let d_min = m.min_free_length().unwrap();
            let h = 1e-4 * c.q[1].max(d_min);
            prop_assume!((c.q[1] - d_min).abs() > 2.0 * h);
            let p = |d: f64| { let mut q = c.q.clone(); q[1] = d; m.potential_energy(&q) - m.gravity_potential(&q) };
            want[1] += (p(c.q[1] + h) - p(c.q[1] - h)) / (2.0 * h);
            fd_row = Some(1e-6 * p(c.q[1]).abs() / c.q[1]);
        }
        for i in 0..n {
            let mut x = e.coriolis[i] - e.gravity[i] - if i < 2 { f[i] } else { 0.0 };
            scale = scale.max(e.coriolis[i].abs()).max(e.gravity[i].abs());
            for k in 0..n {
                let a = if joints || (i >= 2 && k >= 2) { alpha } else { 0.0 };
                let term = e.mass[(i, k)] * (acc[k] + a * c.qd[k]) + k_at[(i, k)] * c.q[k] + d_beta[(i, k)] * c.qd[k];
                x += term;
                scale = scale.max(term.abs());
            }
            want[i] += x;
        }
        let mut diff = &r - &want;
        if let Some(tol) = fd_row {
            prop_assert!(diff[1].abs() <= tol + ROUNDING * scale, "d2 row {:e} > {tol:e}", diff[1]);
            diff[1] = 0.0;
        }
        let d = diff.abs().max();
        prop_assert!(d <= ROUNDING * scale.max(1e-300), "{d:e} against a scale {scale:e}");
    }
}
