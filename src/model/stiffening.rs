//! Geometric stiffening by axial foreshortening in the kinematics of link 2.
//!
//! The paper's beam is linear: a material point sits in frame 2 at (s, w(s)), so a fast
//! rotation softens the beam (centrifugal force without its axial tension) and the model
//! diverges once a joint turns link 2 faster than its first clamped frequency. An inextensible
//! beam's point actually sits at (s − g(s), w(s)) with the foreshortening
//!
//! g(s) = ½∫₀ˢ (∂w/∂σ)² dσ,
//!
//! so that the kinetic energy ½∫m2|ṙ|² contains the centrifugal axial-tension work; num-dual
//! differentiation of that energy produces the stiffening terms by itself (Kane, Ryan &
//! Banerjee 1987; Simo & Vu-Quoc 1986 for the nonlinear reference problem).
//!
//! On element j with Hermite shapes, g = G_{j−1} + ½ u_jᵀH(x)u_j with H(x) = ∫₀ˣ N′N′ᵀdσ and
//! G_{j−1} = Σ_{i<j} ½u_iᵀH(le)u_i: the position depends on every earlier element through the
//! one scalar G_{j−1}, whose gradient is assembled by the chain rule in
//! [`super::mass`]; M becomes dense, the cost O(n²).
//!
//! With foreshortening the integrand is no longer of degree 6: X has degree 5 in x, |ṙ|² up to
//! degree 10, so [`POINTS`] = 6 Gauss points (exact to degree 11) are used per element.

use crate::beam::quadrature::gauss_legendre_on;
use crate::beam::shape::hermite;
use num_dual::Dual64;

/// Gauss points per element with foreshortening (exact to degree 11).
pub const POINTS: usize = 6;

/// H(x) = ∫₀ˣ N′N′ᵀ dσ \\[1/m, 1, m\\] at one point, 4×4 row-major.
pub type Hmat = [[f64; 4]; 4];

/// Precomputed quadrature of a foreshortened element.
#[derive(Clone, Debug)]
pub struct Foreshortening {
    /// (x \\[m\\], weight \\[m\\], N(x), H(x)) per Gauss point.
    pub points: Vec<(f64, f64, [f64; 4], Hmat)>,
    /// H(le): the whole element.
    pub element_h: Hmat,
}

/// N′(x) by num-dual.
fn slopes(x: f64, le: f64) -> [f64; 4] {
    let n = hermite(Dual64::from(x).derivative(), le);
    [n[0].eps, n[1].eps, n[2].eps, n[3].eps]
}

/// H(x) = ∫₀ˣ N′N′ᵀ dσ by 3-point Gauss on \[0, x\] (the integrand has degree 4: exact).
fn h_at(x: f64, le: f64) -> Hmat {
    let mut h = [[0.0; 4]; 4];
    if x <= 0.0 {
        return h;
    }
    let (ss, ws) = gauss_legendre_on(3, x);
    for (s, w) in ss.iter().zip(&ws) {
        let d = slopes(*s, le);
        for a in 0..4 {
            for b in 0..4 {
                h[a][b] += w * d[a] * d[b];
            }
        }
    }
    h
}

/// ½ uᵀ H u for any scalar.
pub fn half_quadratic<D: crate::ad::Real>(h: &Hmat, u: &[D; 4]) -> D {
    let mut acc = D::from(0.0);
    for a in 0..4 {
        let mut row = D::from(0.0);
        for b in 0..4 {
            row += u[b] * h[a][b];
        }
        acc += u[a] * row;
    }
    acc * 0.5
}

/// ([`half_quadratic`] ½uᵀHu, u̇ᵀH·u) for the symmetric `h` and element values `u` with rates
/// `ud`: the foreshortening and its rate, in one pass over H·u.
pub fn half_quadratic_and_rate(h: &Hmat, u: &[f64; 4], ud: &[f64; 4]) -> (f64, f64) {
    let (mut v, mut r) = (0.0, 0.0);
    for a in 0..4 {
        let mut hu = 0.0;
        for b in 0..4 {
            hu += h[a][b] * u[b];
        }
        v += u[a] * hu;
        r += ud[a] * hu;
    }
    (0.5 * v, r)
}

impl Foreshortening {
    /// The quadrature for elements of length `le` \\[m\\].
    pub fn new(le: f64) -> Foreshortening {
        let (xs, ws) = gauss_legendre_on(POINTS, le);
        let points = xs
            .iter()
            .zip(&ws)
            .map(|(&x, &w)| (x, w, hermite(x, le), h_at(x, le)))
            .collect();
        Foreshortening {
            points,
            element_h: h_at(le, le),
        }
    }

    /// ½∫ over the whole element of (w′)² \\[m\\] for nodal values `u`.
    pub fn element(&self, u: &[f64; 4]) -> f64 {
        half_quadratic(&self.element_h, u)
    }

    /// ½∫₀ˣ (w′)² \\[m\\] within an element of length le (x = le is the whole element).
    pub fn partial(&self, u: &[f64; 4], x: f64) -> f64 {
        let le = self.points.iter().map(|p| p.1).sum::<f64>();
        half_quadratic(&h_at(x, le), u)
    }
}
