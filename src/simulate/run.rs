//! A forward run over the solver grid ([`Simulation::run`]): its start (the clamp, consistent
//! accelerations, the first row, the step control), each grid step's integration and row, and
//! the warnings at its end.

use std::rc::Rc;

use super::drive::{JointDrive, checked_force, set_initial_motion};
use super::error::SimError;
use super::forces::ForceInput;
use super::grid::Grid;
use super::outcome::Outcome;
use super::simulation::Simulation;
use super::warnings::{
    control_warnings, drawn_back_warning, energy_balance_warning, raise_link2_rate,
    spin_softening_warning, unresolved_modes_warning,
};
use crate::integrate::control::Controller;
use crate::integrate::{State, Stepper};
use crate::model::Model;

/// Why a grid step failed: inside the integration (the run reports what the step control did
/// so far) or in a restart or drive evaluation around it (it does not).
enum GridFailure {
    Advance(SimError),
    Other(SimError),
}

/// What a run watches for the warnings at its end.
struct Watch {
    /// The joint coordinates at its start.
    q_start: [f64; 2],
    /// The least d2 \[m\] on the grid (a moving hub; else ∞).
    least_d2: f64,
    /// The largest |φ̇| of link 2 \[rad/s\] on the grid and its time \[s\].
    max_rate: (f64, f64),
}

impl Watch {
    /// Watching from the initial state `s`.
    fn new(s: &State) -> Watch {
        Watch {
            q_start: [s.q[0], s.q[1]],
            least_d2: f64::INFINITY,
            max_rate: (0.0, 0.0),
        }
    }

    /// Takes in the state `s` of a grid time (`hub`: whether d2 moves a hub).
    fn see(&mut self, model: &Model, hub: bool, s: &State) {
        if hub {
            self.least_d2 = self.least_d2.min(s.q[1]);
        }
        raise_link2_rate(&mut self.max_rate, model, s);
    }
}

impl Simulation<'_> {
    /// Runs from joint state (`q0`, `qd0`) (elastic coordinates at rest at zero; ignored for a
    /// prescribed motion) over `grid` with `stepper`. `progress(i)` is called after grid step i.
    pub fn run(
        &mut self,
        stepper: &mut dyn Stepper,
        grid: Grid,
        q0: [f64; 2],
        qd0: [f64; 2],
        progress: &mut dyn FnMut(usize),
    ) -> Outcome {
        let n = self.model.dofs();
        let mut s = State::zeros(n);
        s.q[..2].copy_from_slice(&q0);
        s.v[..2].copy_from_slice(&qd0);
        self.run_from(stepper, grid, s, progress)
    }

    /// Runs from a full initial state `s` (its Q, Q̇; accelerations are made consistent).
    /// For a prescribed motion the joint entries are taken from the drive at the grid's first
    /// time t_0 (0, or −before·Δt).
    pub fn run_from(
        &mut self,
        stepper: &mut dyn Stepper,
        grid: Grid,
        mut s: State,
        progress: &mut dyn FnMut(usize),
    ) -> Outcome {
        s.t = grid.time(0);
        if let JointDrive::Motion(e) = self.drive {
            if let Err(err) = set_initial_motion(e, &mut s) {
                let mut out = Outcome::starting_at(s);
                out.failure = Some(SimError::Drive(err));
                return out;
            }
        }
        let mut out = Outcome::starting_at(s.clone());
        let checked = checked_force(self.drive, Rc::clone(&self.drive_error));
        let force_at: &dyn Fn(f64) -> [f64; 2] = &checked;
        if let Err(e) = self.begin(stepper, grid, &mut s, force_at, &mut out) {
            out.failure = Some(e);
            return out;
        }
        let mut watch = Watch::new(&s);
        for i in 1..=grid.total() {
            if let Err(failure) = self.grid_step(stepper, grid, i, &mut s, force_at, &mut out) {
                return self.stopped(out, failure, stepper, s);
            }
            watch.see(self.model, self.clamp.hub, &s);
            progress(i);
        }
        self.finish(stepper, grid, out, s, &watch)
    }

    /// The start of a run at `s` under the joint forces `force_at`: the clamp from its d2,
    /// consistent accelerations, the first row, the step control of `grid`.
    fn begin(
        &mut self,
        stepper: &mut dyn Stepper,
        grid: Grid,
        s: &mut State,
        force_at: &dyn Fn(f64) -> [f64; 2],
        out: &mut Outcome,
    ) -> Result<(), SimError> {
        self.clamp.set(self.model, s)?;
        let t0 = s.t;
        self.restart(s, force_at(t0))?;
        let f0 = self.joint_forces(s, force_at(t0));
        out.rows.push(self.row(s, f0));
        let dt = crate::time_grid::TimeGrid::new(grid.duration, grid.steps).dt();
        self.set_control(grid.control, &*stepper, dt);
        if let Some(c) = self.controller.as_mut() {
            c.observe(s);
        }
        stepper.set_newton_tolerance(None);
        Ok(())
    }

    /// Grid step i: from t_{i−1} to t_i in `grid.substeps` fixed steps or the controller's,
    /// and the row at t_i.
    fn grid_step(
        &mut self,
        stepper: &mut dyn Stepper,
        grid: Grid,
        i: usize,
        s: &mut State,
        force_at: &dyn Fn(f64) -> [f64; 2],
        out: &mut Outcome,
    ) -> Result<(), GridFailure> {
        let (ta, tb) = (grid.time(i - 1), grid.time(i));
        let h = (tb - ta) / grid.substeps as f64;
        // A zero-order hold is constant over the whole grid step; other inputs vary.
        let zoh = matches!(
            self.drive,
            JointDrive::Forces(ForceInput::Table { linear: false, .. })
        );
        let held = force_at(tb);
        let force = move |t: f64| if zoh { held } else { force_at(t) };
        if zoh {
            // The held force jumps at t_{i−1}: restart the accelerations there (as `trial`)
            self.restart(s, held).map_err(GridFailure::Other)?;
        }
        let substeps = if self.controller.is_some() {
            1
        } else {
            grid.substeps
        };
        for k in 0..substeps {
            let t_end = if k + 1 == substeps {
                tb
            } else {
                ta + (k + 1) as f64 * h
            };
            self.advance(stepper, s, t_end, &force, out)
                .map_err(GridFailure::Advance)?;
        }
        let f = match self.power {
            Some((_, _, f)) if self.prescribed() => f,
            _ => self.joint_forces(s, force(tb)),
        };
        self.drive_failure().map_err(GridFailure::Other)?;
        out.rows.push(self.row(s, f));
        Ok(())
    }

    /// The outcome of a run stopped by `failure` at the state `s`.
    fn stopped(
        &self,
        mut out: Outcome,
        failure: GridFailure,
        stepper: &dyn Stepper,
        s: State,
    ) -> Outcome {
        let (e, with_control) = match failure {
            GridFailure::Advance(e) => (e, true),
            GridFailure::Other(e) => (e, false),
        };
        out.failure = Some(e);
        out.counters = stepper.counters();
        if with_control {
            out.control = self.controller.as_ref().map(Controller::stats);
        }
        out.last = s;
        out
    }

    /// The outcome of a completed run at its last state `s`, with its warnings.
    fn finish(
        &self,
        stepper: &dyn Stepper,
        grid: Grid,
        mut out: Outcome,
        s: State,
        watch: &Watch,
    ) -> Outcome {
        let model = self.model;
        if let Some(w) = energy_balance_warning(&out) {
            out.warnings.push(w);
        }
        out.warnings.extend(drawn_back_warning(watch.least_d2));
        if let Some(w) = spin_softening_warning(model, watch.max_rate, [s.q[0], s.q[1]]) {
            out.warnings.push(w);
        }
        if let Some(c) = &self.controller {
            out.warnings.extend(control_warnings(c));
            let jump = self.force_jump(grid, &out);
            if let Some(w) = unresolved_modes_warning(model, &c.stats(), jump, watch.q_start) {
                out.warnings.push(w);
            }
        }
        out.counters = stepper.counters();
        out.control = self.controller.as_ref().map(Controller::stats);
        out.last = s;
        out
    }

    /// The first time \[s\] at which the run's joint force jumps: a held table's first change
    /// between rows, or a force drive that starts at rest on the elastic coordinates with a
    /// non-zero force (a step from the unforced rest before t_0); `None` for a continuous drive
    /// or a prescribed motion.
    fn force_jump(&self, grid: Grid, out: &Outcome) -> Option<f64> {
        match self.drive {
            JointDrive::Forces(ForceInput::Table {
                t,
                f,
                linear: false,
                ..
            }) => f
                .windows(2)
                .zip(t.iter())
                .find(|(w, _)| w[0] != w[1])
                .map(|(_, &t)| t),
            JointDrive::Forces(fi @ ForceInput::Expr(_)) => {
                let t0 = grid.time(0);
                let f0 = fi.checked_at(t0).ok()?;
                let rest = out.rows.first().is_some_and(|r| r.qd == [0.0, 0.0]);
                (rest && (f0[0] != 0.0 || f0[1] != 0.0)).then_some(t0)
            }
            _ => None,
        }
    }
}
