//! The set-up of the least-squares problem ([`super::problem::Problem`]) from its definition
//! ([`super::spec::Spec`]): the rigid motion at the grid points and along the path continued
//! into the windows, the start (the fixed start of SPEC §1, or the pre-actuation's n_pre grid
//! steps before t = 0), the grid times, the measured rows, the force reference and the
//! penalty weights (module docs of [`super`]).

use super::problem::Problem;
use super::spec::{PreStart, Spec};
use crate::integrate::State;
use crate::inverse::error::InverseError;
use crate::model::Model;
use crate::rigid::{JointState, RigidRow, rigid_force, rigid_trajectory};
use crate::trajectory::Trajectory;

/// The problem of a [`Spec`] on a model along a trajectory, and the rigid motion of its rows.
pub(crate) struct Setup<'a> {
    /// The problem, at the solver's substeps.
    pub(crate) problem: Problem<'a>,
    /// The rigid motion and forces at t_0 … t_m.
    pub(crate) rigid: Vec<RigidRow>,
    /// The same along the path continued back, at −n_pre·Δt … −Δt (pre-actuation from the
    /// path; empty otherwise).
    pub(crate) back: Vec<RigidRow>,
    /// The same along the path continued forward, at T + Δt … T + n_post·Δt.
    pub(crate) ahead: Vec<RigidRow>,
    /// n_pre, the held forces before t = 0.
    pub(crate) n_pre: usize,
}

impl<'a> Problem<'a> {
    /// Sets up the problem of `spec` on `model` along `trajectory` (see [`Setup`]); the error
    /// of the rigid inverse kinematics if the path or its continuation into the windows leaves
    /// the workspace.
    pub(crate) fn set_up(
        model: &'a Model,
        trajectory: &Trajectory,
        spec: &Spec,
    ) -> Result<Setup<'a>, InverseError> {
        let rigid = model.rigid();
        let m = spec.steps;
        let rows = rigid_trajectory(&rigid, trajectory, spec.branch, spec.duration, spec.steps)?;
        let dt = spec.duration / m as f64;
        let (n_pre, n_post) = (
            whole_steps(spec.pre_actuation, dt),
            whole_steps(spec.post_actuation, dt),
        );
        let (back, ahead) = windows(&rigid, trajectory, spec, &rows, [n_pre, n_post], dt)?;
        let (start, start_force) = start(&rigid, model.dofs(), &rows[0], back.first(), n_pre, dt);
        let times = grid_times(spec, n_pre, &ahead, dt);
        let measured = measured(spec, trajectory, &times, &rows, &ahead, n_pre);
        let reference = reference(&back, &rows, &ahead, start_force, n_pre);
        let problem = Problem {
            model,
            start,
            start_force,
            times,
            measured,
            reference,
            weights: penalty_weights(model, &rows, spec.lambda),
            regularization: spec.regularization,
            substeps: spec.substeps.max(1),
        };
        Ok(Setup {
            problem,
            rigid: rows,
            back,
            ahead,
            n_pre,
        })
    }
}

/// A window of `w` \[s\] in whole grid steps of `dt` \[s\]: ⌈w/Δt⌉, at least 1 for w > 0.
fn whole_steps(w: f64, dt: f64) -> usize {
    if w > 0.0 {
        ((w / dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize
    } else {
        0
    }
}

/// The rigid motion along the path continued back, t_j = −(n_pre − j)·Δt, j = 0…n_pre − 1
/// (pre-actuation from the path only; empty otherwise), and forward, T + j·Δt, j = 1…n_post
/// (`n` = \[n_pre, n_post\], `rows` the rigid motion on the path's grid).
fn windows(
    rigid: &Model,
    trajectory: &Trajectory,
    spec: &Spec,
    rows: &[RigidRow],
    n: [usize; 2],
    dt: f64,
) -> Result<(Vec<RigidRow>, Vec<RigidRow>), InverseError> {
    let [n_pre, n_post] = n;
    let back = if n_pre > 0 && spec.pre_start == PreStart::Path {
        let times: Vec<f64> = (0..n_pre)
            .rev()
            .map(|j| -((n_pre - j) as f64) * dt)
            .collect();
        let mut b = continued(rigid, trajectory, spec.branch, &times, rows[0].state.q)?;
        b.reverse();
        b
    } else {
        vec![]
    };
    let ahead = {
        let times: Vec<f64> = (1..=n_post)
            .map(|j| spec.duration + j as f64 * dt)
            .collect();
        let end = rows[spec.steps].state.q;
        continued(rigid, trajectory, spec.branch, &times, end)?
    };
    Ok((back, ahead))
}

/// The start state of `n` coordinates and the force held before the first step: on the rigid
/// motion of the path continued back at −n_pre·Δt (`first_back`, its first row), at rest at
/// the start pose of `r0` held by the rigid static force (pre-actuation from rest), or the
/// fixed start at t = 0 under F^r(0) (no pre-actuation); elastic coordinates zero.
fn start(
    rigid: &Model,
    n: usize,
    r0: &RigidRow,
    first_back: Option<&RigidRow>,
    n_pre: usize,
    dt: f64,
) -> (State, [f64; 2]) {
    let mut start = State::zeros(n);
    start.q[..2].copy_from_slice(&r0.state.q);
    let start_force = if let Some(b) = first_back {
        start.t = -(n_pre as f64) * dt;
        start.q[..2].copy_from_slice(&b.state.q);
        start.v[..2].copy_from_slice(&b.state.qd);
        b.f
    } else if n_pre > 0 {
        start.t = -(n_pre as f64) * dt;
        rigid_force(
            rigid,
            &JointState {
                q: r0.state.q,
                qd: [0.0; 2],
                qdd: [0.0; 2],
            },
        )
    } else {
        start.v[..2].copy_from_slice(&r0.state.qd);
        r0.f
    };
    (start, start_force)
}

/// The grid times: −n_pre·Δt … −Δt, the path's t_0 … t_m (t_m = T exactly), then the
/// times of the window after T (`ahead`).
fn grid_times(spec: &Spec, n_pre: usize, ahead: &[RigidRow], dt: f64) -> Vec<f64> {
    let m = spec.steps;
    let grid = |i: usize| {
        if i == m {
            spec.duration
        } else {
            spec.duration * i as f64 / m as f64
        }
    };
    let mut times: Vec<f64> = (0..n_pre).map(|j| -((n_pre - j) as f64) * dt).collect();
    times.extend((0..=m).map(grid));
    times.extend(ahead.iter().map(|r| r.t));
    times
}

/// The measured rows (index, χ, weight): the path on \[0, T\] (t_0 included when
/// pre-actuated, since the start tip then depends on the forces), the path continued in a
/// window at its weight when that is positive.
fn measured(
    spec: &Spec,
    trajectory: &Trajectory,
    times: &[f64],
    rows: &[RigidRow],
    ahead: &[RigidRow],
    n_pre: usize,
) -> Vec<(usize, [f64; 2], f64)> {
    let (m, n_post) = (spec.steps, ahead.len());
    let first = if n_pre > 0 { 0 } else { 1 };
    let [w_pre, w_post] = spec.window_weights;
    let mut measured: Vec<(usize, [f64; 2], f64)> = vec![];
    if w_pre > 0.0 {
        measured.extend((1..n_pre).map(|j| (j, trajectory.derivatives(times[j]).0, w_pre)));
    }
    measured.extend((first..=m).map(|i| (n_pre + i, trajectory.derivatives(rows[i].t).0, 1.0)));
    if w_post > 0.0 {
        measured.extend((1..=n_post).map(|j| {
            (
                n_pre + m + j,
                trajectory.derivatives(ahead[j - 1].t).0,
                w_post,
            )
        }));
    }
    measured
}

/// The rigid reference R_j of the held forces, j = 1…P: the rigid forces along the path
/// continued back (F_j held over (t_{j−1}, t_j]: the rigid force at its end, t_{n_pre} = 0),
/// or the start force before t = 0 without them; the rigid forces on the path and after T.
fn reference(
    back: &[RigidRow],
    rows: &[RigidRow],
    ahead: &[RigidRow],
    start_force: [f64; 2],
    n_pre: usize,
) -> Vec<[f64; 2]> {
    let mut reference = if back.is_empty() {
        vec![start_force; n_pre]
    } else {
        back[1..].iter().map(|b| b.f).chain([rows[0].f]).collect()
    };
    reference.extend(rows[1..].iter().map(|r| r.f));
    reference.extend(ahead.iter().map(|r| r.f));
    reference
}

/// The penalty weights √λ·ℓ/s_k (ℓ = L1 + L2 \[m\], s_k the RMS over the grid of the rigid
/// force component k, floored at 1e-3 of the other's) of `lambda` λ.
fn penalty_weights(model: &Model, rows: &[RigidRow], lambda: f64) -> [f64; 2] {
    let rms =
        |k: usize| (rows.iter().map(|r| r.f[k] * r.f[k]).sum::<f64>() / rows.len() as f64).sqrt();
    let (s0, s1) = (rms(0), rms(1));
    let scale = [
        s0.max(1e-3 * s1).max(f64::MIN_POSITIVE),
        s1.max(1e-3 * s0).max(f64::MIN_POSITIVE),
    ];
    let reach = model.geometry.l1 + model.geometry.l2;
    let lw = lambda.sqrt() * reach;
    [lw / scale[0], lw / scale[1]]
}

/// The rigid motion and forces along the path continued to `times` (each beyond the path's
/// \[0, T\], in order away from it), revolute angles kept on the branch of `anchor` (the
/// joint coordinates where the continuation starts) by unwrapping whole turns.
fn continued(
    rigid: &Model,
    trajectory: &Trajectory,
    branch: crate::robot::Branch,
    times: &[f64],
    anchor: [f64; 2],
) -> Result<Vec<RigidRow>, InverseError> {
    let mut prev = anchor;
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        let mut st = crate::rigid::joint_state(
            &rigid.geometry,
            branch,
            t,
            trajectory.derivatives(t).into(),
        )?;
        for k in 0..2 {
            if rigid.is_revolute(k) {
                let tau = std::f64::consts::TAU;
                st.q[k] += ((prev[k] - st.q[k]) / tau).round() * tau;
            }
        }
        prev = st.q;
        let f = rigid_force(rigid, &st);
        out.push(RigidRow { t, state: st, f });
    }
    Ok(out)
}
