//! The least-squares problem of the whole-horizon inverse ([`super`]): its data (the fixed
//! start or the pre-actuation's, the grid, the measured rows, the force reference and the
//! penalty weights), its forward runs (open-loop, or closed-loop under a step's policy), its
//! residual vector and its linearization about a run ([`super::linearize`]).

use super::linearize::{Call, Recorder, Space, grid_step_map, tip_jacobian};
use super::{PreStart, Regularization, Settings, refresh_substeps};
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::integrate::{State, Stepper};
use crate::inverse::InverseError;
use crate::model::Model;
use crate::rigid::{JointState, RigidRow, rigid_force, rigid_trajectory};
use crate::simulate::{JointDrive, SimError, Simulation, forces::ForceInput};
use crate::trajectory::Trajectory;
use nalgebra::DMatrix;

/// One forward run: the states at the grid points, the forces it held and, when recorded,
/// the steps taken.
pub(super) struct Run {
    pub(super) states: Vec<State>,
    pub(super) forces: Vec<[f64; 2]>,
    pub(super) calls: Vec<Vec<Call>>,
    pub(super) clamped: Vec<usize>,
}

/// The held force of a grid step from its index, the state and the force held before it.
pub(super) type Control<'c> = dyn FnMut(usize, &State, [f64; 2]) -> [f64; 2] + 'c;

/// Why a rollout ended early.
pub(super) enum Stopped {
    /// The simulator failed.
    Failed(SimError),
    /// The cost so far exceeded the rollout's limit.
    Exceeded,
}

/// A run linearized: the sensitivity space, the grid step maps and the measured tips.
pub(super) struct Linear {
    pub(super) space: Space,
    pub(super) maps: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    pub(super) tips: Vec<Option<(DMatrix<f64>, [f64; 2])>>,
    pub(super) penalty: Vec<[f64; 2]>,
}

/// The fixed parts of the problem.
pub(super) struct Problem<'a> {
    pub(super) model: &'a Model,
    pub(super) start: State,
    pub(super) start_force: [f64; 2],
    /// Grid times, index 0 the start, 1…P the ends of the held steps.
    pub(super) times: Vec<f64>,
    /// (index, χ, weight) of each measured state: the desired tip there and its residual's
    /// weight (1 on the path's \[0, T\]).
    pub(super) measured: Vec<(usize, [f64; 2], f64)>,
    pub(super) reference: Vec<[f64; 2]>,
    pub(super) weights: [f64; 2],
    pub(super) regularization: Regularization,
    pub(super) substeps: usize,
    /// The stable inverse's stopping rule (tolerance \[m\], first and last state index): an
    /// accepted step whose run keeps the tip within the tolerance of the path at the measured
    /// indices in that range ends the iteration as converged (`None`: the horizon solver's
    /// rule, on the relative cost decrease alone).
    pub(super) tracking: Option<(f64, usize, usize)>,
}

impl Problem<'_> {
    pub(super) fn unknowns(&self) -> usize {
        self.times.len() - 1
    }

    /// Substeps per evaluation of the residual Jacobians in the linearization, at the current
    /// substeps ([`refresh_substeps`] of the grid step).
    pub(super) fn refresh(&self) -> usize {
        let dt = self.times.get(1).map_or(0.0, |t1| t1 - self.times[0]);
        refresh_substeps(dt, self.substeps)
    }

    /// A forward run of the whole horizon: the held force of grid step j + 1 (0-based j) is
    /// `control(j, x_j, F_j)` — the state at grid index j and the force held before it (the
    /// start force for j = 0).
    ///
    /// With a `limit` \[m²\] the run stops as [`Stopped::Exceeded`] as soon as the cost of the
    /// rows and forces so far exceeds it (a sum of squares only grows, so such a trial cannot
    /// be accepted; this keeps a wild trial from being integrated to its end).
    pub(super) fn rollout(
        &self,
        stepper: &mut GeneralizedAlpha,
        control: &mut Control<'_>,
        substeps: usize,
        record: bool,
        limit: Option<f64>,
    ) -> (Run, Option<Stopped>) {
        let drive = JointDrive::Forces(ForceInput::Zero);
        let mut sim = Simulation::new(self.model, &drive);
        stepper.reset();
        let mut rec = Recorder {
            inner: stepper,
            calls: vec![],
            on: record,
        };
        let mut s = self.start.clone();
        let mut run = Run {
            states: vec![],
            forces: vec![],
            calls: vec![vec![]],
            clamped: vec![0],
        };
        if let Err(e) = sim.start(&mut s, self.start_force) {
            return (run, Some(Stopped::Failed(e)));
        }
        run.states.push(s.clone());
        let mut measured = self.measured.iter().peekable();
        let mut partial = 0.0;
        let mut prev = self.start_force;
        for j in 0..self.unknowns() {
            let f = control(j, &s, prev);
            match sim.trial(&mut rec, &s, self.times[j + 1], substeps, f) {
                Ok(trial) => {
                    sim.commit(&trial);
                    run.calls.push(std::mem::take(&mut rec.calls));
                    run.clamped.push(trial.clamped);
                    run.forces.push(f);
                    s = trial.state;
                    run.states.push(s.clone());
                    if let Some(limit) = limit {
                        partial += norm2(&self.penalty_residual(j, f, prev));
                        while let Some(&&(i, chi, w)) = measured.peek() {
                            if i > j + 1 {
                                break;
                            }
                            partial += norm2(&self.tip_residual(chi, w, &run.states[i]));
                            measured.next();
                        }
                        if partial > limit || partial.is_nan() {
                            return (run, Some(Stopped::Exceeded));
                        }
                    }
                    prev = f;
                }
                Err(e) => return (run, Some(Stopped::Failed(e))),
            }
        }
        (run, None)
    }

    /// The open-loop run of `forces`.
    pub(super) fn open_loop(
        &self,
        stepper: &mut GeneralizedAlpha,
        forces: &[[f64; 2]],
        substeps: usize,
        record: bool,
    ) -> (Run, Option<SimError>) {
        let (run, stop) = self.rollout(stepper, &mut |j, _, _| forces[j], substeps, record, None);
        let failure = match stop {
            Some(Stopped::Failed(e)) => Some(e),
            _ => None,
        };
        (run, failure)
    }

    /// The residual vector r = (χ − χ^C at the measured rows; the weighted force penalty).
    pub(super) fn residual(&self, run: &Run) -> Vec<f64> {
        let forces = &run.forces;
        let mut r = Vec::with_capacity(2 * self.measured.len() + 2 * forces.len());
        for &(k, chi, w) in &self.measured {
            r.extend(self.tip_residual(chi, w, &run.states[k]));
        }
        for (j, f) in forces.iter().enumerate() {
            r.extend(self.penalty_residual(j, *f, self.held_before(forces, j)));
        }
        r
    }

    /// max |χ − χ^C| \[m\] of `run` over the measured indices a…b.
    pub(super) fn tracking_error(&self, run: &Run, a: usize, b: usize) -> f64 {
        self.measured
            .iter()
            .filter(|m| (a..=b).contains(&m.0))
            .filter_map(|&(i, chi, _)| {
                let tip = self.model.tip(&run.states.get(i)?.q);
                Some((chi[0] - tip[0]).hypot(chi[1] - tip[1]))
            })
            .fold(0.0, f64::max)
    }

    /// The force held before grid step j + 1 (0-based j) under `forces`: F_j, or the start
    /// force for j = 0.
    pub(super) fn held_before(&self, forces: &[[f64; 2]], j: usize) -> [f64; 2] {
        if j == 0 {
            self.start_force
        } else {
            forces[j - 1]
        }
    }

    /// w·(χ − χ^C) of a measured state (χ the desired tip there, w its weight).
    pub(super) fn tip_residual(&self, chi: [f64; 2], w: f64, s: &State) -> [f64; 2] {
        let tip = self.model.tip(&s.q);
        [w * (chi[0] - tip[0]), w * (chi[1] - tip[1])]
    }

    /// W·(F_j − R_j) of the force `f` held over grid step j + 1 (0-based j), `prev` the force
    /// held before it (the start force for j = 0), the smooth reference's R_j.
    pub(super) fn penalty_residual(&self, j: usize, f: [f64; 2], prev: [f64; 2]) -> [f64; 2] {
        let refv = match self.regularization {
            Regularization::Rigid => self.reference[j],
            Regularization::Smooth => prev,
        };
        [
            self.weights[0] * (f[0] - refv[0]),
            self.weights[1] * (f[1] - refv[1]),
        ]
    }

    pub(super) fn free_after(&self, clamped: usize) -> Vec<usize> {
        let mut f = vec![0, 1];
        if self.model.elements > 0 {
            f.extend(2 + 2 * clamped..self.model.dofs());
        }
        f
    }

    /// The linearization of a recorded run with residuals `r`: the grid step maps on the union
    /// of its free sets and the tip Jacobians at the measured indices; `None` if a step's
    /// matrix is singular.
    pub(super) fn linearize(&self, run: &Run, r: &[f64], coefficients: [f64; 4]) -> Option<Linear> {
        let model = self.model;
        let n = model.dofs();
        let p = self.unknowns();
        let mut union = vec![false; n];
        for calls in &run.calls {
            for c in calls {
                for &i in &c.free {
                    union[i] = true;
                }
            }
        }
        for &c in &run.clamped[1..] {
            for i in self.free_after(c) {
                union[i] = true;
            }
        }
        let space = Space::new((0..n).filter(|&i| union[i]).collect(), n);
        let (u, d) = (space.len(), space.grid_dim());
        let mut maps = Vec::with_capacity(p);
        for j in 1..=p {
            maps.push(grid_step_map(
                model,
                coefficients,
                &space,
                &run.states[j - 1],
                &run.calls[j],
                &run.states[j],
                &self.free_after(run.clamped[j]),
                self.refresh(),
            )?);
        }
        let mut tips = vec![None; p + 1];
        for (k, &(i, _, w)) in self.measured.iter().enumerate() {
            let t = tip_jacobian(model, &run.states[i].q, &space);
            let mut c = DMatrix::zeros(2, d);
            c.columns_mut(0, u).copy_from(&(t * w));
            tips[i] = Some((c, [r[2 * k], r[2 * k + 1]]));
        }
        let ntip = 2 * self.measured.len();
        let penalty = (0..p)
            .map(|j| [r[ntip + 2 * j], r[ntip + 2 * j + 1]])
            .collect();
        Some(Linear {
            space,
            maps,
            tips,
            penalty,
        })
    }

    /// The deviation z_j = (x_j − x̄_j, F_j − F̄_j) of a state and the force held before it
    /// from the linearized run's, x = (Q, Q̇) on the space (the grid step maps' state).
    pub(super) fn deviation(
        &self,
        lin: &Linear,
        base: &Run,
        j: usize,
        s: &State,
        prev: [f64; 2],
    ) -> nalgebra::DVector<f64> {
        let u = lin.space.len();
        let d = lin.space.grid_dim();
        let mut z = nalgebra::DVector::zeros(d + 2);
        let b = &base.states[j];
        for (p, &c) in lin.space.coords.iter().enumerate() {
            z[p] = s.q[c] - b.q[c];
            z[u + p] = s.v[c] - b.v[c];
        }
        let fb = self.held_before(&base.forces, j);
        z[d] = prev[0] - fb[0];
        z[d + 1] = prev[1] - fb[1];
        z
    }
}

impl Problem<'_> {
    /// The same problem over its first `unknowns` held forces (the measured rows up to there),
    /// integrated with `substeps`.
    pub(super) fn prefix(&self, unknowns: usize, substeps: usize) -> Problem<'_> {
        Problem {
            model: self.model,
            start: self.start.clone(),
            start_force: self.start_force,
            times: self.times[..=unknowns].to_vec(),
            measured: self
                .measured
                .iter()
                .copied()
                .filter(|m| m.0 <= unknowns)
                .collect(),
            reference: self.reference[..unknowns].to_vec(),
            weights: self.weights,
            regularization: self.regularization,
            substeps,
            tracking: self.tracking,
        }
    }
}

/// The problem of `settings` on `model` along `trajectory` (module docs of [`super`]): the
/// rigid motion at the grid points, the fixed start (or the pre-actuation's start, n_pre grid
/// steps before t = 0), the measured rows, the force reference and the penalty weights.
pub(super) struct Setup<'a> {
    /// The problem, at the solver's substeps.
    pub(super) problem: Problem<'a>,
    /// The rigid motion and forces at t_0 … t_m.
    pub(super) rigid: Vec<RigidRow>,
    /// The same along the path continued back, at −n_pre·Δt … −Δt (pre-actuation from the
    /// path; empty otherwise).
    pub(super) back: Vec<RigidRow>,
    /// The same along the path continued forward, at T + Δt … T + n_post·Δt.
    pub(super) ahead: Vec<RigidRow>,
    /// n_pre, the held forces before t = 0.
    pub(super) n_pre: usize,
}

impl<'a> Problem<'a> {
    /// Sets up the problem (see [`Setup`]); the error of the rigid inverse kinematics if the
    /// path or its continuation into the windows leaves the workspace.
    pub(super) fn set_up(
        model: &'a Model,
        trajectory: &Trajectory,
        settings: &Settings,
    ) -> Result<Setup<'a>, InverseError> {
        let rigid = model.rigid();
        let m = settings.steps;
        let rows = rigid_trajectory(
            &rigid,
            trajectory,
            settings.branch,
            settings.duration,
            settings.steps,
        )?;
        let dt = settings.duration / m as f64;
        let whole = |w: f64| {
            if w > 0.0 {
                ((w / dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize
            } else {
                0
            }
        };
        let (n_pre, n_post) = (
            whole(settings.pre_actuation),
            whole(settings.post_actuation),
        );
        let n = model.dofs();
        let r0 = &rows[0];
        let mut start = State::zeros(n);
        start.q[..2].copy_from_slice(&r0.state.q);
        // The rigid motion along the path continued back, t_j = −(n_pre − j)·Δt, j = 0…n_pre − 1,
        // and forward, T + j·Δt, j = 1…n_post.
        let back = if n_pre > 0 && settings.pre_start == PreStart::Path {
            let times: Vec<f64> = (0..n_pre)
                .rev()
                .map(|j| -((n_pre - j) as f64) * dt)
                .collect();
            let mut b = continued(&rigid, trajectory, settings.branch, &times, r0.state.q)?;
            b.reverse();
            b
        } else {
            vec![]
        };
        let ahead = {
            let times: Vec<f64> = (1..=n_post)
                .map(|j| settings.duration + j as f64 * dt)
                .collect();
            continued(&rigid, trajectory, settings.branch, &times, rows[m].state.q)?
        };
        let start_force = if let Some(b) = back.first() {
            start.t = -(n_pre as f64) * dt;
            start.q[..2].copy_from_slice(&b.state.q);
            start.v[..2].copy_from_slice(&b.state.qd);
            b.f
        } else if n_pre > 0 {
            start.t = -(n_pre as f64) * dt;
            rigid_force(
                &rigid,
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
        let grid = |i: usize| {
            if i == m {
                settings.duration
            } else {
                settings.duration * i as f64 / m as f64
            }
        };
        let mut times: Vec<f64> = (0..n_pre).map(|j| -((n_pre - j) as f64) * dt).collect();
        times.extend((0..=m).map(grid));
        times.extend(ahead.iter().map(|r| r.t));
        // The measured rows: the path on [0, T] (t_0 included when pre-actuated, since the
        // start tip then depends on the forces), the path continued in a window at its weight
        // when that is positive.
        let first = if n_pre > 0 { 0 } else { 1 };
        let [w_pre, w_post] = settings.window_weights;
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
        let mut reference = if back.is_empty() {
            vec![start_force; n_pre]
        } else {
            // F_j held over (t_{j−1}, t_j]: the rigid force at its end, t_{n_pre} = 0.
            back[1..].iter().map(|b| b.f).chain([r0.f]).collect()
        };
        reference.extend(rows[1..].iter().map(|r| r.f));
        reference.extend(ahead.iter().map(|r| r.f));
        let rms = |k: usize| {
            (rows.iter().map(|r| r.f[k] * r.f[k]).sum::<f64>() / rows.len() as f64).sqrt()
        };
        let (s0, s1) = (rms(0), rms(1));
        let scale = [
            s0.max(1e-3 * s1).max(f64::MIN_POSITIVE),
            s1.max(1e-3 * s0).max(f64::MIN_POSITIVE),
        ];
        let reach = model.geometry.l1 + model.geometry.l2;
        let lw = settings.lambda.sqrt() * reach;
        let problem = Problem {
            model,
            start,
            start_force,
            times,
            measured,
            reference,
            weights: [lw / scale[0], lw / scale[1]],
            regularization: settings.regularization,
            substeps: settings.substeps.max(1),
            tracking: None,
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

/// |r|², the cost of a residual vector r \[m²\].
pub(super) fn norm2(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}
