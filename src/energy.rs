//! The kinetic energy, evaluated directly (paper eqs. 8, 16, 17; SPEC §1).
//!
//! T = T1 + T2 + T_p with T1 = ½∫₀^L1 (m1/L1)|ṙ1|² dσ (= ½m1ḋ1² for a P joint 1,
//! ½(m1L1²/3)θ̇1² for an R joint 1), T2 = ½∫₀^L2 m2|ṙ|² ds and T_p = ½mt|χ̇|².
//! Velocities ṙ are the num-dual derivative of the position along Q̇ (r(Q + εQ̇)), so this is the
//! energy itself, not a quadratic form built from a mass matrix. Generic in the scalar, so that
//! num-dual can differentiate T itself ([`crate::model::reference`]).

use crate::ad::Real;
use crate::beam::quadrature::gauss_legendre_on;
use crate::beam::shape::{deflection, hermite};
use crate::model::Model;
use num_dual::Dual;

/// Quadrature points per element that [`kinetic_energy`] uses by default: more than the fast
/// path's [`crate::model::LINK2_POINTS`], so that agreement also shows that rule to be exact.
pub const REFERENCE_POINTS: usize = 6;

/// T(Q, Q̇) \[J\] with `points` Gauss–Legendre points per element of link 2 (and per link 1).
/// `q`, `qd`: length [`Model::dofs`].
pub fn kinetic_energy<D: Real>(model: &Model, q: &[D], qd: &[D], points: usize) -> D {
    let geo = &model.geometry;
    // r(Q + εQ̇): the ε-part of each position is its velocity.
    let z: Vec<Dual<D>> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    let half = |v: [Dual<D>; 2]| (v[0].eps * v[0].eps + v[1].eps * v[1].eps) * 0.5;
    let mut t = D::from(0.0);

    let (ss, vs) = gauss_legendre_on(points.max(2), geo.l1);
    for (sigma, w) in ss.iter().zip(&vs) {
        t += half(geo.link1_point(z[0], *sigma)) * (model.m1 / geo.l1 * w);
    }
    let le = model.element_length();
    // With foreshortening the integrand has degree 10: at least 8 points (exact to 15).
    let stiff = model.geometric_stiffening();
    let (xs, ws) = gauss_legendre_on(if stiff { points.max(8) } else { points }, le);
    let frame = geo.link2_frame(z[0], z[1]);
    let mut shortening = Dual::<D>::from(0.0); // ½∫₀^{(j−1)le} (w′)² so far
    for j in 1..=model.elements.max(1) {
        let u = model.element_u(&z, j);
        for (x, w) in xs.iter().zip(&ws) {
            let nn = hermite(*x, le);
            let s = (j - 1) as f64 * le + x;
            let axial = geo.abscissa(z[1], s)
                - if stiff {
                    shortening + half_slope_integral(&u, *x, le)
                } else {
                    Dual::from(0.0)
                };
            let r = frame.to_base(axial, deflection(&nn, &u));
            t += half(r) * (model.m2 * w);
        }
        if stiff {
            shortening += half_slope_integral(&u, le, le);
        }
    }
    if let Some(mt) = model.payload {
        let w = if model.elements == 0 {
            Dual::from(0.0)
        } else {
            z[2 * model.elements + 2]
        };
        t += half(frame.to_base(geo.abscissa(z[1], geo.l2) - shortening, w)) * mt;
    }
    t
}

/// ½∫₀ˣ (∂w/∂σ)² dσ on one element with nodal values `u`, the slope w′ from the num-dual
/// derivative of the shape functions in σ, integrated by 3-point Gauss (degree 4: exact).
fn half_slope_integral<D: Real>(u: &[D; 4], x: f64, le: f64) -> D {
    if x <= 0.0 {
        return D::from(0.0);
    }
    let (ss, ws) = gauss_legendre_on(3, x);
    let mut acc = D::from(0.0);
    for (s, w) in ss.iter().zip(&ws) {
        let d = hermite(num_dual::Dual64::from(*s).derivative(), le);
        let slope = u[0] * d[0].eps + u[1] * d[1].eps + u[2] * d[2].eps + u[3] * d[3].eps;
        acc += slope * slope * *w;
    }
    acc * 0.5
}
