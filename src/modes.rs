//! Natural frequencies of link 2 with the joints locked (SPEC §4 `flexlink modes`).
//!
//! With q1, q2 held fixed and u = 0, small elastic vibrations obey M_uu·ü + K_uu·u = 0 on the
//! active (unclamped) elastic coordinates; the frequencies are the roots ω of
//! det(K_uu − ω²M_uu) = 0, from the symmetric eigenproblem of L⁻¹M_uuL⁻ᵀ with K_uu = LLᵀ
//! (Cholesky), eigenvalues 1/ω². The consistent mass matrix makes these Rayleigh–Ritz upper bounds that converge
//! from above as n grows.

use crate::model::{Model, ModelError};
use nalgebra::DMatrix;

/// Natural frequencies ω \[rad/s\], ascending, with the joints locked at (`q1`, `q2`).
/// Empty for the rigid robot or when every node is clamped.
pub fn natural_frequencies(model: &Model, q1: f64, q2: f64) -> Result<Vec<f64>, ModelError> {
    let n = model.dofs();
    let mut q = vec![0.0; n];
    q[0] = q1;
    q[1] = q2;
    let active: Vec<usize> = model.active(q2)?.into_iter().filter(|&i| i >= 2).collect();
    if active.is_empty() {
        return Ok(vec![]);
    }
    let m = model.mass_matrix(&q);
    let pick = |a: &DMatrix<f64>| {
        DMatrix::from_fn(active.len(), active.len(), |r, c| a[(active[r], active[c])])
    };
    let (muu, kuu) = (pick(&m), pick(&model.stiffness_at(q2)));
    // Eigenvalues μ = 1/ω² of L_K⁻¹·M_uu·L_K⁻ᵀ (K_uu = L_K·L_Kᵀ, positive definite since at
    // least node 0 is clamped): the low modes, which matter, are the large μ and so come out
    // with relative accuracy of order machine ε, not ε·(ω_max/ω)² as from M⁻¹K.
    let breakdown = ModelError::Breakdown {
        what: "Cholesky factor of the clamped stiffness block (too ill-conditioned)",
    };
    let chol = kuu.cholesky().ok_or(breakdown.clone())?;
    let linv = chol.l().try_inverse().ok_or(breakdown)?;
    let a = &linv * muu * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    // A μ within total·ε of the largest is rounding, not a mode.
    let total = eig.eigenvalues.len();
    let largest = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let floor = total as f64 * f64::EPSILON * largest;
    let count = eig
        .eigenvalues
        .iter()
        .filter(|&&mu| mu <= floor || mu.is_nan())
        .count();
    if count > 0 {
        return Err(ModelError::Unresolved { count, total });
    }
    let mut w: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|&mu| mu.recip().sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}
