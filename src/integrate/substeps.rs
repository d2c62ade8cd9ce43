//! The automatic substep rule: steps that resolve the highest frequency of the linearized
//! free system, within a cap.

use crate::model::Model;

/// Largest h·ω_max that the automatic substep rule allows: 2.
///
/// A joint force applied to the clamped root of a very flexible link 2 excites the highest
/// free mode (the root section turning against the lagging beam) with a large amplitude. At
/// h·ω_max ≫ 1 generalized-α does not resolve it, and the unresolved whip of the root angle
/// couples through the centrifugal terms into the linear beam's divergence above its first
/// frequency: on the paper's C_PR scene (ω_max ≈ 400 rad/s) the grid step 10 ms blows up
/// within 0.1 s, while 5 ms substeps run the whole 4 s and agree with 1 ms substeps.
pub const MAX_H_OMEGA: f64 = 2.0;
/// Cap of the fixed automatic rule ([`auto_substeps`]: the base of the stable and horizon
/// inverses' substeps, the sweep's and the golden forward runs): a stiff beam (ω_max ~ 1e7
/// rad/s) whose motion is smooth keeps a step of at most 1/8 of the grid step rather than
/// thousands of substeps. Where the cap leaves h·ω_max above [`MAX_H_OMEGA`], the stable and
/// horizon inverses warn (`run::command`); `simulate` and the paper's algorithm choose their
/// steps by accuracy instead ([`super::control`]).
pub const MAX_AUTO_SUBSTEPS: usize = 8;

/// The highest frequency ω_max \[rad/s\] of the linearized free system (joints free, u = 0)
/// at joint coordinates `q`: the largest root of det(K − ω²M) = 0 on the active coordinates.
/// 0 where the active set or the mass matrix's factor cannot be formed (then no mode is
/// known to be unresolved).
pub fn highest_frequency(model: &Model, q: [f64; 2]) -> f64 {
    let n = model.dofs();
    let mut full = vec![0.0; n];
    full[..2].copy_from_slice(&q);
    let Ok(active) = model.active(q[1]) else {
        return 0.0;
    };
    let m = model.mass_matrix(&full);
    let pick = |a: &nalgebra::DMatrix<f64>| {
        nalgebra::DMatrix::from_fn(active.len(), active.len(), |r, c| a[(active[r], active[c])])
    };
    let Some(chol) = pick(&m).cholesky() else {
        return 0.0;
    };
    let Some(li) = chol.l().try_inverse() else {
        return 0.0;
    };
    let a = &li * pick(&model.stiffness_at(q[1])) * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    a.symmetric_eigen().eigenvalues.max().max(0.0).sqrt()
}

/// Substeps per grid step Δt when the scene does not set them: the least k with
/// (Δt/k)·ω_max ≤ [`MAX_H_OMEGA`], at most [`MAX_AUTO_SUBSTEPS`]; 1 for the explicit method.
pub fn auto_substeps(model: &Model, q: [f64; 2], dt: f64) -> usize {
    let w = highest_frequency(model, q);
    ((dt * w / MAX_H_OMEGA).ceil() as usize).clamp(1, MAX_AUTO_SUBSTEPS)
}
