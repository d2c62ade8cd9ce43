//! Natural frequencies of link 2 with the joints locked (SPEC §4 `flexlink modes`).
//!
//! With q1, q2 held fixed and u = 0, small elastic vibrations obey M_uu·ü + K_uu·u = 0 on the
//! active (unclamped) elastic coordinates; the frequencies are the roots ω of
//! det(K_uu − ω²M_uu) = 0, found from the symmetric eigenproblem of L⁻¹K_uuL⁻ᵀ with M_uu = LLᵀ
//! (Cholesky). The consistent mass matrix makes these Rayleigh–Ritz upper bounds that converge
//! from above as n grows.

use crate::model::{Model, ModelError};
use nalgebra::DMatrix;

/// Natural frequencies ω [rad/s], ascending, with the joints locked at (`q1`, `q2`).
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
    let (muu, kuu) = (pick(&m), pick(&model.stiffness));
    let chol = muu
        .cholesky()
        .expect("internal invariant: the elastic mass block is positive definite");
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .expect("internal invariant: a Cholesky factor with positive diagonal is invertible");
    let a = &linv * kuu * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut w: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|&l2| l2.max(0.0).sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}
