//! The zeros of the linearized tip output: the zero dynamics that make tip tracking of a
//! flexible arm non-minimum-phase, and the pre- and post-actuation windows they ask for.
//!
//! # Linearization
//! About a state x̄ = (Q̄, Q̇̄, Q̈̄) of the flexible model under the held force F̄, on the free
//! coordinates (the hub's clamped nodes of a P joint 2 are not coordinates), the equations of
//! motion (paper eq. 2, r(Q, Q̇, Q̈) = F) give
//!
//! M·δQ̈ + R_V·δQ̇ + R_Q·δQ = E·δF, δy = C·δQ,
//!
//! with M, R_Q = ∂r/∂Q, R_V = ∂r/∂Q̇ from [`Model::residual_tangent`] (exact: num-dual), E the
//! joint rows, y = χ^C the tip and C = ∂χ^C/∂Q ([`super::horizon::linearize::tip_jacobian`]).
//! In x = (δQ, δQ̇): ẋ = A·x + B·δF, δy = [C 0]·x, A = [0 I; −M⁻¹R_Q −M⁻¹R_V], B = [0; M⁻¹E].
//!
//! # Zeros
//! The output has relative degree 2 in both components when Γ = C·M⁻¹·E (2 × 2, the tip's
//! instantaneous response to the joint forces) is invertible: ÿ = C_a·x + Γ·δF with
//! C_a = −C·M⁻¹·[R_Q R_V]. Holding y ≡ 0 needs δF = −Γ⁻¹·C_a·x, and the motion that remains
//! lives on V = {x : C·δQ = 0, C·δQ̇ = 0} (dimension 2u − 4), invariant under
//! A_cl = A − B·Γ⁻¹·C_a. The zeros are the eigenvalues of A_cl on V, Nᵀ·A_cl·N with N an
//! orthonormal basis of V (Isidori, *Nonlinear Control Systems*, §4.3; for the flexible arm,
//! De Luca & Siciliano 1993 and Kwon & Book 1994): the transmission zeros of the square
//! system. A zero with positive real part is an unstable mode of the inverse run forward in
//! time — the causal inverse (the paper's algorithm) grows like e^{σt}, σ the largest such real
//! part — and its bounded, non-causal inverse needs the unstable part solved backwards from the
//! future: pre-actuation (Devasia, Chen & Paden 1996).
//!
//! # Windows
//! A zero's mode decays by e^{−|Re z|·t}; a window of ln(1/ε)/|Re z| lets it fall to
//! ε = [`WINDOW_DECAY`] ([`window`], bounded by [`MAX_WINDOW_FACTOR`]·T). A zero with |Re|
//! below [`MARGINAL`]·|z| (undamped oscillatory zero dynamics) neither grows nor decays, needs
//! no window and is left out of the rates ([`slowest_rates`]). Which rate along the path sets
//! each window is the stable inverse's choice ([`super::stable::windows`]).

use crate::dynamics::tangent::Tangent;
use crate::integrate::State;
use crate::model::Model;
use nalgebra::{Complex, DMatrix};

pub use super::error::ZerosError;

/// ε of the windows: the slowest zero's mode decays to 1e-3 across each window.
pub const WINDOW_DECAY: f64 = 1e-3;
/// A zero whose |Re z| is below this fraction of |z| counts as marginal (undamped): 1e-6.
pub const MARGINAL: f64 = 1e-6;
/// The longest window, in multiples of the scene's duration T: 2.
pub const MAX_WINDOW_FACTOR: f64 = 2.0;

/// The zeros of the linearized tip output at `state` (its accelerations consistent with the
/// held force), on the free coordinates `free` (ascending, 0 and 1 among them), sorted by real
/// part then imaginary part \[1/s\].
pub fn tip_zeros(
    model: &Model,
    state: &State,
    free: &[usize],
) -> Result<Vec<Complex<f64>>, ZerosError> {
    let t = state.t;
    let u = free.len();
    let mut tan = Tangent::zeros(model.dofs());
    model.residual_tangent(&state.q, &state.v, &state.acc, &mut tan);
    let pick = |full: &DMatrix<f64>| DMatrix::from_fn(u, u, |r, c| full[(free[r], free[c])]);
    let (m, rq, rv) = (pick(&tan.mass), pick(&tan.rq), pick(&tan.rv));
    let space = super::horizon::linearize::Space::new(free.to_vec(), model.dofs());
    let c = super::horizon::linearize::tip_jacobian(model, &state.q, &space);
    let (a, b) = state_space([m, rq, rv], free, t)?;
    let n = 2 * u;
    // ÿ = C_a·x + Γ·δF: C_a = C·(rows u.. of A), Γ = C·(rows u.. of B).
    let ca = &c * a.view((u, 0), (u, n));
    let gamma = &c * b.view((u, 0), (u, 2));
    let gi = gamma
        .clone()
        .try_inverse()
        .filter(|g| g.iter().all(|x| x.is_finite()))
        .ok_or(ZerosError::SingularGain { t })?;
    let cond = gamma.norm() * gi.norm();
    if !cond.is_finite() || cond > 1e12 {
        return Err(ZerosError::SingularGain { t });
    }
    let acl = &a - &b * (&gi * &ca);
    // V = ker [C 0; 0 C]: the right singular vectors beyond the rank of the 4 × 2u matrix.
    let mut h = DMatrix::zeros(n, n);
    h.view_mut((0, 0), (2, u)).copy_from(&c);
    h.view_mut((2, u), (2, u)).copy_from(&c);
    // Rows 4…2u − 1 of h stay zero: its SVD is that of the 4 × 2u constraint.
    let svd = h.svd(false, true);
    let vt = svd.v_t.expect("v_t requested");
    let order = {
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        idx
    };
    let basis = DMatrix::from_fn(n, n - 4, |r, k| vt[(order[k + 4], r)]);
    let az = basis.tr_mul(&(&acl * &basis));
    let mut z = eigenvalues(az).ok_or(ZerosError::Eigenvalues { t })?;
    z.sort_by(|p, q| p.re.total_cmp(&q.re).then(p.im.total_cmp(&q.im)));
    Ok(z)
}

/// A = \[0 I; −M⁻¹R_Q −M⁻¹R_V\], B = \[0; M⁻¹E\] of ẋ = A·x + B·δF from `mrq` = (M, R_Q,
/// R_V) on the free coordinates `free` at time `t` \[s\] (module docs); the error if M is
/// singular.
fn state_space(
    mrq: [DMatrix<f64>; 3],
    free: &[usize],
    t: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), ZerosError> {
    let [m, rq, rv] = mrq;
    let u = free.len();
    let lu = m.lu();
    let mut rhs = DMatrix::zeros(u, 2 * u + 2);
    rhs.view_mut((0, 0), (u, u)).copy_from(&rq);
    rhs.view_mut((0, u), (u, u)).copy_from(&rv);
    for k in 0..2 {
        if let Some(r) = free.iter().position(|&i| i == k) {
            rhs[(r, 2 * u + k)] = 1.0;
        }
    }
    let sol = lu.solve(&rhs).ok_or(ZerosError::SingularMass { t })?;
    // A = [0 I; −M⁻¹R_Q −M⁻¹R_V], B = [0; M⁻¹E].
    let n = 2 * u;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 2);
    for i in 0..u {
        a[(i, u + i)] = 1.0;
        for j in 0..n {
            a[(u + i, j)] = -sol[(i, j)];
        }
        for k in 0..2 {
            b[(u + i, k)] = sol[(i, n + k)];
        }
    }
    Ok((a, b))
}

/// The eigenvalues of a real square matrix from its real Schur form T (nalgebra's
/// `Schur`): the 1 × 1 blocks of T's diagonal and the pairs of its 2 × 2 blocks. `None` if
/// the QR iteration does not converge or a value is not finite.
fn eigenvalues(a: DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    let (_, t) = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 100 * n.max(1))?.unpack();
    let mut z = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            // [a b; c d]: λ = (a + d)/2 ± √(((a − d)/2)² + b·c).
            let (p, q, r, s) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            let mean = 0.5 * (p + s);
            let disc = (0.5 * (p - s)).powi(2) + q * r;
            if disc >= 0.0 {
                z.push(Complex::new(mean - disc.sqrt(), 0.0));
                z.push(Complex::new(mean + disc.sqrt(), 0.0));
            } else {
                z.push(Complex::new(mean, -(-disc).sqrt()));
                z.push(Complex::new(mean, (-disc).sqrt()));
            }
            i += 2;
        } else {
            z.push(Complex::new(t[(i, i)], 0.0));
            i += 1;
        }
    }
    z.iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
        .then_some(z)
}

/// Whether a zero is marginal (module docs): |Re z| < [`MARGINAL`]·|z|.
pub fn is_marginal(z: Complex<f64>) -> bool {
    z.re.abs() < MARGINAL * z.norm()
}

/// The decay rates that set the windows: (σ_u, σ_s), the smallest positive real part and the
/// smallest |Re| of a negative one, marginal zeros left out \[1/s\].
pub fn slowest_rates(zeros: &[Complex<f64>]) -> (Option<f64>, Option<f64>) {
    let mut unstable: Option<f64> = None;
    let mut stable: Option<f64> = None;
    for &z in zeros.iter().filter(|z| !is_marginal(**z)) {
        if z.re > 0.0 {
            unstable = Some(unstable.map_or(z.re, |s| s.min(z.re)));
        } else {
            stable = Some(stable.map_or(-z.re, |s| s.min(-z.re)));
        }
    }
    (unstable, stable)
}

/// A window \[s\] for a decay rate σ \[1/s\]: ln(1/[`WINDOW_DECAY`])/σ, bounded by
/// [`MAX_WINDOW_FACTOR`]·`duration`; 0 without a rate.
pub fn window(rate: Option<f64>, duration: f64) -> f64 {
    match rate {
        Some(s) if s > 0.0 => ((1.0 / WINDOW_DECAY).ln() / s).min(MAX_WINDOW_FACTOR * duration),
        _ => 0.0,
    }
}

/// The zeros at time `t` of the path: the flexible arm on the rigid motion there (rigid IK of
/// χ(t), χ̇(t), χ̈(t) on `branch`), undeformed, its accelerations consistent with the rigid
/// force F^r(t) (the inverse solvers' start, SPEC §1).
pub fn path_zeros(
    model: &Model,
    trajectory: &crate::trajectory::Trajectory,
    branch: crate::robot::Branch,
    t: f64,
) -> Result<Vec<Complex<f64>>, super::error::InverseError> {
    let rigid = model.rigid();
    let st =
        crate::rigid::joint_state(&rigid.geometry, branch, t, trajectory.derivatives(t).into())?;
    let f = crate::rigid::rigid_force(&rigid, &st);
    let mut s = State::zeros(model.dofs());
    s.t = t;
    s.q[..2].copy_from_slice(&st.q);
    s.v[..2].copy_from_slice(&st.qd);
    let drive = crate::simulate::JointDrive::Forces(crate::simulate::forces::ForceInput::Zero);
    let mut sim = crate::simulate::Simulation::new(model, &drive);
    sim.start(&mut s, f)?;
    let free = model.active(s.q[1]).map_err(ZerosError::Model)?;
    Ok(tip_zeros(model, &s, &free)?)
}
