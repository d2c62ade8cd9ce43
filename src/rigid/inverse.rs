//! Rigid inverse dynamics on the solver grid (the paper's step 1).
//!
//! f = M_r·q̈ + C_r·q̇ + D_r·q̇ − G_r with M_r, C_r·q̇, G_r the rigid model's
//! ([`Model`] with `elements = 0`, equal to the flexible model's joint block at u = 0) and
//! D_r = α·M_r when damping acts on the joints (eq. 4), 0 otherwise.

use super::ik::{IkError, JointState, joint_state};
use crate::model::Model;
use crate::robot::Branch;
use crate::trajectory::Trajectory;
use nalgebra::{Matrix2, Vector2};

/// One row of `flexlink rigid`: time \[s\], joint state and joint forces \[N or N·m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidRow {
    /// t \[s\].
    pub t: f64,
    /// Joint state at t.
    pub state: JointState,
    /// (f1, f2).
    pub f: [f64; 2],
}

/// The joint forces that drive the rigid robot `rigid` (n = 0) along `state`.
pub fn rigid_force(rigid: &Model, state: &JointState) -> [f64; 2] {
    let e = rigid.evaluate(&state.q, &state.qd);
    let m = Matrix2::new(
        e.mass[(0, 0)],
        e.mass[(0, 1)],
        e.mass[(1, 0)],
        e.mass[(1, 1)],
    );
    let d = rigid.damping_matrix(&e.mass, &[0.0; 2]);
    let d = Matrix2::new(d[(0, 0)], d[(0, 1)], d[(1, 0)], d[(1, 1)]);
    let qd = Vector2::from(state.qd);
    let f = m * Vector2::from(state.qdd)
        + d * qd
        + Vector2::new(e.coriolis[0] - e.gravity[0], e.coriolis[1] - e.gravity[1]);
    [f[0], f[1]]
}

/// Largest mismatch between a joint's change over a grid step and the change its rates and
/// accelerations at both ends predict, relative to the size of that prediction's terms (see
/// `branch_change`): 0.25. The prediction (the trapezoid rule with its end correction) is
/// exact for cubics; on a smooth path its error is h⁵·|q⁽⁵⁾|/720, about (h·ω)⁴/720 of the
/// step's change for motion at the rate ω \[rad/s\], so it reaches a quarter of it only at
/// h·ω ≈ 3.6, a grid that cannot resolve the path at all. A branch change (q1 jumping by π as
/// an RR tip passes through the base of an arm with L1 = L2, θ2 flipping sign) is a change of
/// O(1) rad where the rates predict a small one.
pub const JUMP_TOL: f64 = 0.25;

/// Absolute floor of the mismatch, in rad for an R joint and relative to the reach L1 + L2 for
/// a P joint: 1e-6, above the closed forms' resolution √(2ε) ≈ 1.5e-8 near a singular pose
/// (acos near ±1) and far below any branch change, for a joint at rest at both ends.
pub const JUMP_FLOOR: f64 = 1e-6;

/// The rigid joint state on the path at `t` \[s\]: the path's derivatives (an error naming the
/// key, the expression and the time where they are not finite) and [`joint_state`].
///
/// # Errors
/// [`IkError::Path`] for a non-finite path, else those of [`joint_state`].
pub fn path_state(
    geo: &crate::kinematics::Geometry,
    branch: Branch,
    trajectory: &Trajectory,
    t: f64,
) -> Result<JointState, IkError> {
    let (p, v, a) = trajectory.checked_derivatives(t)?;
    joint_state(geo, branch, t, [p, v, a])
}

/// Checks the grid step from `a` (at `ta`, tip `pa`) to `b` (at `tb`, tip `pb`) \[s, m\] for a
/// jump: for each joint, Δq = q_b − q_a against the corrected trapezoid
/// h·(q̇_a + q̇_b)/2 + h²·(q̈_a − q̈_b)/12 (h = t_b − t_a); a mismatch above [`JUMP_TOL`] times
/// h·(|q̇_a| + |q̇_b|)/2 + h²·(|q̈_a| + |q̈_b|)/12 plus [`JUMP_FLOOR`] (rad, or ×(L1 + L2) m)
/// is a branch change between the samples ([`IkError::BranchChange`]).
fn branch_change(
    rigid: &Model,
    (ta, pa, a): (f64, [f64; 2], &JointState),
    (tb, pb, b): (f64, [f64; 2], &JointState),
) -> Result<(), IkError> {
    let h = tb - ta;
    let reach = rigid.geometry.l1 + rigid.geometry.l2;
    for k in 0..2 {
        let dq = b.q[k] - a.q[k];
        let predicted = h * (a.qd[k] + b.qd[k]) / 2.0 + h * h * (a.qdd[k] - b.qdd[k]) / 12.0;
        let size = h * (a.qd[k].abs() + b.qd[k].abs()) / 2.0
            + h * h * (a.qdd[k].abs() + b.qdd[k].abs()) / 12.0;
        let (floor, unit) = if rigid.is_revolute(k) {
            (JUMP_FLOOR, "rad")
        } else {
            (JUMP_FLOOR * reach, "m")
        };
        if (dq - predicted).abs() > JUMP_TOL * size + floor {
            return Err(IkError::BranchChange {
                t0: ta,
                t1: tb,
                p0: pa,
                p1: pb,
                joint: k + 1,
                dq,
                predicted,
                unit,
            });
        }
    }
    Ok(())
}

/// Rigid IK and inverse dynamics at t_i = i·T/m, i = 0…m. Angles of R joints are unwrapped
/// along the grid (continuous, not folded to (−π, π]).
///
/// # Errors
/// [`IkError`] naming the time (and the point): a path expression that is not finite
/// ([`path_state`]), a point outside the workspace, a singular pose at a grid time, or a branch
/// change between two grid times ([`IkError::BranchChange`], [`JUMP_TOL`]).
pub fn rigid_trajectory(
    rigid: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    duration: f64,
    steps: usize,
) -> Result<Vec<RigidRow>, IkError> {
    let mut rows: Vec<RigidRow> = Vec::with_capacity(steps + 1);
    let mut previous_tip = [0.0; 2];
    for i in 0..=steps {
        // (the same grid as `simulate::Grid::time`: the last point exactly T)
        let t = if i == steps {
            duration
        } else {
            duration * i as f64 / steps as f64
        };
        let (p, v, a) = trajectory.checked_derivatives(t)?;
        let mut state = joint_state(&rigid.geometry, branch, t, [p, v, a])?;
        if let Some(prev) = rows.last() {
            for k in 0..2 {
                if rigid.is_revolute(k) {
                    let tau = std::f64::consts::TAU;
                    state.q[k] += ((prev.state.q[k] - state.q[k]) / tau).round() * tau;
                }
            }
            branch_change(rigid, (prev.t, previous_tip, &prev.state), (t, p, &state))?;
        }
        previous_tip = p;
        let f = rigid_force(rigid, &state);
        rows.push(RigidRow { t, state, f });
    }
    Ok(rows)
}
