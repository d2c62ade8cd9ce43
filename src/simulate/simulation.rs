//! The forward-run driver ([`Simulation`]): the model, its drive, the hub clamp, the cached
//! energy of the current state, and the state's consistent restart. Its runs are in `run.rs`,
//! its steps in `step.rs`, their bookkeeping in `ledger.rs`, the inverse solvers' trials in
//! `trial.rs`.

use std::cell::Cell;
use std::rc::Rc;

use super::clamp::Clamp;
use super::drive::{JointDrive, motion_at};
use super::error::SimError;
use super::outcome::Row;
use super::restart::{RestartCache, consistent_accelerations};
use crate::expr::EvalError;
use crate::integrate::State;
use crate::integrate::control::Controller;
use crate::model::Model;

/// The forward-run driver: the model, its drive, and the hub bookkeeping.
pub struct Simulation<'a> {
    pub(super) model: &'a Model,
    pub(super) drive: &'a JointDrive,
    /// The hub clamp right now.
    pub(super) clamp: Clamp,
    /// (E, Q̇ᵀDQ̇, joint forces) at the current state (cached between steps).
    pub(super) power: Option<(f64, f64, [f64; 2])>,
    /// Whether steps book work, dissipation and energy (off inside [`Simulation::trial`],
    /// whose bookkeeping nobody reads).
    pub(super) booking: bool,
    /// The last state [`Simulation::restart`] saw, with its M_ff factor and force-free residual.
    restart_cache: Option<RestartCache>,
    /// The first drive evaluation that was not finite, if any: the integrator sees NaN there
    /// (and fails at once), and the driver stops with [`SimError::Drive`] after the step
    /// ([`Simulation::drive_failure`]). Shared with the force closures of a run.
    pub(super) drive_error: Rc<Cell<Option<EvalError>>>,
    /// The step controller of a controlled run or inverse solve.
    pub(super) controller: Option<Controller>,
}

impl<'a> Simulation<'a> {
    /// A driver for `model` under `drive`.
    pub fn new(model: &'a Model, drive: &'a JointDrive) -> Simulation<'a> {
        Simulation {
            model,
            drive,
            clamp: Clamp::new(model),
            power: None,
            booking: true,
            restart_cache: None,
            drive_error: Rc::default(),
            controller: None,
        }
    }

    /// [`SimError::Drive`] if a drive evaluation since the last call was not finite.
    pub(super) fn drive_failure(&self) -> Result<(), SimError> {
        match self.drive_error.take() {
            Some(e) => Err(SimError::Drive(e)),
            None => Ok(()),
        }
    }

    /// Whether the joints follow a prescribed motion.
    pub(super) fn prescribed(&self) -> bool {
        matches!(self.drive, JointDrive::Motion(_))
    }

    /// Free coordinates for the current clamp.
    pub(super) fn free(&self) -> Vec<usize> {
        self.clamp.free(self.model, self.prescribed())
    }

    /// Fixed coordinates at t: prescribed joints and clamped elastic coordinates.
    pub(super) fn fixed(&self, t: f64) -> Vec<(usize, f64, f64, f64)> {
        let mut out = Vec::with_capacity(2 + 2 * self.clamp.clamped);
        if let JointDrive::Motion(e) = self.drive {
            out.extend(motion_at(e, t, &self.drive_error));
        }
        self.clamp.fixed_into(self.model, &mut out);
        out
    }

    /// Joint forces at `s` (prescribed motion: the joint rows of the residual with F = 0).
    pub(super) fn joint_forces(&self, s: &State, input_force: [f64; 2]) -> [f64; 2] {
        if !self.prescribed() {
            return input_force;
        }
        let n = self.model.dofs();
        let mut work = crate::model::mass::Evaluation::zeros(n);
        let mut res = nalgebra::DVector::zeros(n);
        self.model
            .residual_into(&s.q, &s.v, &s.acc, [0.0, 0.0], &mut work, &mut res);
        [res[0], res[1]]
    }

    /// The output row at `s` (its energy from the cache that [`Self::book`] keeps for the
    /// current state).
    pub(super) fn row(&self, s: &State, f: [f64; 2]) -> Row {
        let (w, sl) = self.model.tip_deflection(&s.q);
        Row {
            t: s.t,
            q: [s.q[0], s.q[1]],
            qd: [s.v[0], s.v[1]],
            f,
            tip: self.model.tip(&s.q),
            w_tip: w,
            slope_tip: sl,
            energy: match self.power {
                Some((e, _, _)) => e,
                None => self.model.total_energy(&s.q, &s.v),
            },
        }
    }

    /// Restarts the state at `s`: consistent accelerations on the free set under `force`
    /// ([`Model::acceleration_system`]), and a = Q̈.
    ///
    /// The system is kept for the last state restarted,
    /// so the trials of an inverse solver from one state under different forces cost a
    /// triangular solve each; the arithmetic is the same on a hit as on a miss, so a replay
    /// restarts bit for bit as its trial did.
    pub(super) fn restart(&mut self, s: &mut State, force: [f64; 2]) -> Result<(), SimError> {
        s.apply_fixed(&self.fixed(s.t));
        self.drive_failure()?;
        let free = self.free();
        consistent_accelerations(&mut self.restart_cache, self.model, s, free, force)
    }
}
