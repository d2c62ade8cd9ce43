//! Gauss–Legendre quadrature.
//!
//! A p-point rule integrates polynomials of degree ≤ 2p − 1 exactly; the model picks p from the
//! degree of each integrand (see [`crate::model`]), so the element integrals are exact, not
//! approximate.

/// Nodes and weights of the p-point Gauss–Legendre rule on \[−1, 1\], by Newton's method on the
/// Legendre polynomial P_p (three-term recurrence), converged to machine precision.
///
/// Returns `(nodes, weights)`, each of length `p`, nodes ascending.
pub fn gauss_legendre(p: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; p];
    let mut weights = vec![0.0; p];
    for i in 0..p {
        // Chebyshev-like initial guess for the i-th root (descending), refined by Newton.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (p as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (pn, dpn) = legendre(p, x);
            dp = dpn;
            let dx = pn / dpn;
            x -= dx;
            if dx.abs() <= 4.0 * f64::EPSILON {
                break;
            }
        }
        let (_, dpn) = legendre(p, x);
        if dpn.is_finite() {
            dp = dpn;
        }
        nodes[p - 1 - i] = x;
        weights[p - 1 - i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// P_p(x) and its derivative by the three-term recurrence.
fn legendre(p: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if p == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=p {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let dp = p as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

/// The p-point rule mapped to \[0, h\]: `(nodes, weights)` with Σ weights = h.
pub fn gauss_legendre_on(p: usize, h: f64) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre(p);
    (
        x.iter().map(|xi| 0.5 * h * (xi + 1.0)).collect(),
        w.iter().map(|wi| 0.5 * h * wi).collect(),
    )
}

/// Gauss–Legendre points per element for link 2: the kinetic-energy integrand |ṙ|² (and JᵀJ,
/// Jᵀa) is a polynomial of degree 6 in x (ṙ is cubic), so 4 points (exact to degree 7) suffice.
pub const LINK2_POINTS: usize = 4;
/// Gauss–Legendre points for link 1, a rigid rod: |ṙ|² is quadratic in σ, 2 points are exact.
pub const LINK1_POINTS: usize = 2;
