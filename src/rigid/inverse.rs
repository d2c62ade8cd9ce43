//! Rigid inverse dynamics on the solver grid (the paper's step 1).
//!
//! f = M_r·q̈ + C_r·q̇ + D_r·q̇ − G_r with M_r, C_r·q̇, G_r the rigid model's
//! ([`Model`] with `elements = 0`, equal to the flexible model's joint block at u = 0) and
//! D_r = α·M_r when damping acts on the joints (eq. 4), 0 otherwise.

use super::ik::{IkError, JointState, joint_state};
use crate::model::Model;
use crate::scene::Branch;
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
    let d = rigid.damping_matrix(&e.mass);
    let d = Matrix2::new(d[(0, 0)], d[(0, 1)], d[(1, 0)], d[(1, 1)]);
    let qd = Vector2::from(state.qd);
    let f = m * Vector2::from(state.qdd)
        + d * qd
        + Vector2::new(e.coriolis[0] - e.gravity[0], e.coriolis[1] - e.gravity[1]);
    [f[0], f[1]]
}

/// Rigid IK and inverse dynamics at t_i = i·T/m, i = 0…m. Angles of R joints are unwrapped
/// along the grid (continuous, not folded to (−π, π]).
pub fn rigid_trajectory(
    rigid: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    duration: f64,
    steps: usize,
) -> Result<Vec<RigidRow>, IkError> {
    let mut rows: Vec<RigidRow> = Vec::with_capacity(steps + 1);
    for i in 0..=steps {
        // (the same grid as `simulate::Grid::time`: the last point exactly T)
        let t = if i == steps {
            duration
        } else {
            duration * i as f64 / steps as f64
        };
        let (p, v, a) = trajectory.derivatives(t);
        let mut state = joint_state(&rigid.geometry, branch, t, [p, v, a])?;
        if let Some(prev) = rows.last() {
            for k in 0..2 {
                if rigid.is_revolute(k) {
                    let tau = std::f64::consts::TAU;
                    state.q[k] += ((prev.state.q[k] - state.q[k]) / tau).round() * tau;
                }
            }
        }
        let f = rigid_force(rigid, &state);
        rows.push(RigidRow { t, state, f });
    }
    Ok(rows)
}
