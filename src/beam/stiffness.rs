//! Element stiffness from the strain energy, by automatic differentiation.
//!
//! P_j = ½ ∫₀^le E·I (∂²w/∂x²)² dx = ½ Q_jᵀ K_j Q_j (paper eqs. 18–19). K_j is the num-dual
//! Hessian of P_j with respect to Q_j; the curvature N″(x) is itself the num-dual second
//! derivative of the shape functions. The integrand is quadratic in x, so the 2-point
//! Gauss–Legendre rule is exact.

use super::quadrature::gauss_legendre_on;
use super::shape::hermite;
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual2_64, hessian};

/// Curvatures N_k″(x) \[1/m for k = 1, 3; dimensionless for k = 2, 4\] at `x` \[m\].
pub fn curvatures(x: f64, le: f64) -> [f64; 4] {
    let n = hermite(Dual2_64::from_re(x).derivative(), le);
    [n[0].v2, n[1].v2, n[2].v2, n[3].v2]
}

/// Element stiffness K_j \[N/m, N, N·m\] (4×4) of a beam element of bending stiffness `ei` \[N·m²\]
/// and length `le` \[m\], as ∂²P_j/∂Q_j².
pub fn element_stiffness(ei: f64, le: f64) -> SMatrix<f64, 4, 4> {
    let (xs, ws) = gauss_legendre_on(2, le);
    let kappa: Vec<[f64; 4]> = xs.iter().map(|&x| curvatures(x, le)).collect();
    let energy = |u: SVector<num_dual::Dual2SVec64<4>, 4>| {
        let mut p = num_dual::Dual2SVec64::<4>::from_re(0.0);
        for (k, w) in kappa.iter().zip(&ws) {
            let curv = u[0] * k[0] + u[1] * k[1] + u[2] * k[2] + u[3] * k[3];
            p += curv * curv * (0.5 * ei * w);
        }
        p
    };
    let (_, _, h) = hessian(energy, &SVector::<f64, 4>::zeros());
    h
}
