//! Properties of the AD-derived model M(Q), C(Q,Q̇)·Q̇, K, D (SPEC §1; paper eqs. 2–20).
//!
//! Every expected value comes from an independent route: the directly evaluated kinetic energy,
//! the literal num-dual Hessian and eq. 3, central finite differences, the textbook consistent
//! beam matrices, or rigid 2-DOF models derived by hand (`common::rigid_by_hand`). One file per
//! module: `mass.rs`, `dynamics.rs`, `beam.rs`, `kinematics.rs`; here `model`'s own D (eq. 4).

#![allow(clippy::needless_range_loop)] // index loops read as the formulas do

#[path = "../common/mod.rs"]
mod common;

mod beam;
mod dynamics;
mod kinematics;
mod mass;

use common::*;
use nalgebra::DMatrix;
use proptest::prelude::*;

proptest! {
    #![proptest_config(proptest_config())]

    /// D = α M + β K (eq. 4), α only on the elastic block when `damping.joints = false`. For the
    /// hub-aligned link 2 (SPEC §1) the β part acts on the rates at fixed ξ = (s − s_h)/d2: its
    /// elastic block is β·K(d2), it is symmetric, and it dissipates nothing when d2 moves at a
    /// fixed shape in ξ (the slopes ∂w/∂s = (∂w/∂ξ)/d2 changing at −u·ḋ2/d2, the displacements
    /// still): there Q̇ᵀ·D_β·Q̇ = 0, and D_β·Q̇ = 0 (D_β is positive semi-definite).
    #[test]
    fn rayleigh_damping(c in case_strategy(), q2d in -1.0f64..1.0) {
        let m = c.model.mass_matrix(&c.q);
        let d = c.model.damping_matrix(&m, &c.q);
        let n = m.nrows();
        let mut alpha_part = DMatrix::zeros(n, n);
        if let Some(r) = c.model.damping {
            alpha_part = &m * r.alpha;
            if !r.joints {
                for i in 0..n { for k in 0..n {
                    if i < 2 || k < 2 { alpha_part[(i, k)] = 0.0; }
                } }
            }
        }
        let beta = c.model.damping.map_or(0.0, |r| r.beta);
        let k = c.model.stiffness_at(c.q[1]);
        let d_beta = &d - &alpha_part;
        if !c.model.hub_aligned() {
            let expected = &alpha_part + &*k * beta;
            prop_assert!(rel_err(d.as_slice(), expected.as_slice(), 0.0) <= ROUNDING);
        } else {
            let scale = d_beta.amax().max(1e-300);
            prop_assert!((&d_beta - d_beta.transpose()).amax() <= 1e-12 * scale);
            let block = d_beta.view((2, 2), (n - 2, n - 2)) - k.view((2, 2), (n - 2, n - 2)) * beta;
            prop_assert!(block.amax() <= 1e-12 * scale, "elastic block {block}");
            let d2 = c.q[1];
            let d_min = c.model.min_free_length().unwrap();
            let mut v = nalgebra::DVector::zeros(n);
            v[0] = 0.3;
            v[1] = q2d;
            if d2 > d_min {
                for i in (5..n).step_by(2) {
                    v[i] = -c.q[i] * q2d / d2;
                }
            }
            let dv = &d_beta * &v;
            let vscale = scale * v.amax();
            prop_assert!(dv.amax() <= 1e-11 * vscale, "D_β·Q̇ = {dv} at a fixed shape");
        }
    }
}
