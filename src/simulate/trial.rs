//! The step-by-step driver of the inverse solvers: trial integrations from an accepted state
//! ([`Simulation::trial`]) that leave the driver as it was until one is accepted
//! ([`Simulation::commit`]), and the step control they run under.

use super::error::SimError;
use super::outcome::{HubEvent, Outcome};
use super::simulation::Simulation;
use super::warnings::control_warnings;
use crate::integrate::control::{Control, ControlStats, Controller};
use crate::integrate::{State, Stepper};

/// The result of [`Simulation::trial`].
#[derive(Clone, Debug)]
pub struct Trial {
    /// The state reached.
    pub state: State,
    /// Clamped nodes after it.
    pub clamped: usize,
    /// Hub events inside it.
    pub events: Vec<HubEvent>,
    /// The step controller after it (a controlled driver).
    pub control: Option<Controller>,
}

impl Simulation<'_> {
    /// Runs the trials of an inverse solver under step control at `control` (`None`: the
    /// fixed substeps each trial names), for a run on a grid of step `dt` \[s\] with
    /// `stepper`'s method; call before [`Simulation::start`].
    pub fn set_control(&mut self, control: Option<Control>, stepper: &dyn Stepper, dt: f64) {
        self.controller = match (control, stepper.error_coefficient()) {
            (Some(c), Some(k)) => {
                let mut ctl = Controller::new(self.model, c, k, dt);
                ctl.floor_at(crate::integrate::control::highest_locked_frequency(
                    self.model,
                ));
                Some(ctl)
            }
            _ => None,
        };
    }

    /// What the step control has done so far (`None` at fixed steps).
    pub fn control_stats(&self) -> Option<ControlStats> {
        self.controller.as_ref().map(Controller::stats)
    }

    /// The warnings of the step control's limits so far ([`super::control_warnings`]; none at fixed
    /// steps).
    pub fn control_warnings(&self) -> Vec<String> {
        self.controller
            .as_ref()
            .map(control_warnings)
            .unwrap_or_default()
    }

    /// Prepares `s` as the initial state of a step-by-step driver (the inverse solvers): sets
    /// the clamp from its d2, the fixed coordinates, and consistent accelerations under
    /// `force`.
    pub fn start(&mut self, s: &mut State, force: [f64; 2]) -> Result<(), SimError> {
        self.clamp.set(self.model, s)?;
        self.power = None;
        if let Some(c) = self.controller.as_mut() {
            c.observe(s);
        }
        self.restart(s, force)
    }

    /// One trial integration from `s` to `t_end` under the constant joint force `f` (a
    /// zero-order hold), hub events included, without changing the driver: returns the state
    /// reached and the driver bookkeeping to [`Simulation::commit`] if it is accepted.
    pub fn trial(
        &mut self,
        stepper: &mut dyn Stepper,
        s: &State,
        t_end: f64,
        substeps: usize,
        f: [f64; 2],
    ) -> Result<Trial, SimError> {
        let (clamp0, power0) = (self.clamp, self.power);
        let control0 = self.controller.clone();
        self.booking = false;
        let mut scratch = Outcome::starting_at(s.clone());
        let mut st = s.clone();
        let force = move |_t: f64| f;
        // The force jumps to `f` at s.t: consistent accelerations there (Q̈(t⁺), and a = Q̈ as
        // at a start), or the step would carry Q̈(t⁻) and lose an order of accuracy.
        if let Err(e) = self.restart(&mut st, f) {
            self.booking = true;
            return Err(e);
        }
        let t0 = s.t;
        let k = if self.controller.is_some() {
            1
        } else {
            substeps.max(1)
        };
        // The substep times of `run_from`, to the last bit, so that a replay re-runs the same
        // steps.
        let h = (t_end - t0) / k as f64;
        let mut r = Ok(());
        for i in 1..=k {
            let ti = if i == k { t_end } else { t0 + i as f64 * h };
            r = self.advance(stepper, &mut st, ti, &force, &mut scratch);
            if r.is_err() {
                break;
            }
        }
        let control = std::mem::replace(&mut self.controller, control0);
        let trial = Trial {
            state: st,
            clamped: self.clamp.clamped,
            events: scratch.events,
            control,
        };
        self.clamp = clamp0;
        self.power = power0;
        self.booking = true;
        r.map(|_| trial)
    }

    /// Accepts a [`Trial`]: the driver continues from its state.
    pub fn commit(&mut self, trial: &Trial) {
        self.clamp.clamped = trial.clamped;
        self.power = None;
        if trial.control.is_some() {
            self.controller.clone_from(&trial.control);
        }
    }
}
