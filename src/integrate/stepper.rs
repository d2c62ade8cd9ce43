//! The seam every integrator implements ([`Stepper`]): one step of the equations of motion,
//! with what it needs besides the state ([`StepContext`]) and the work it counts ([`Counters`]).

use super::error::StepError;
use super::newton::NewtonTolerance;
use super::state::State;
use crate::model::Model;

/// Values of the non-free coordinates at time t: (index, q, q̇, q̈).
pub type Fixed<'a> = &'a dyn Fn(f64) -> Vec<(usize, f64, f64, f64)>;

/// What a step needs besides the state.
pub struct StepContext<'a> {
    /// The unknown coordinates (ascending 0-based indices into Q).
    pub free: &'a [usize],
    /// The prescribed ones at time t (clamped elastic coordinates: zeros).
    pub fixed: Fixed<'a>,
    /// Joint forces (f1, f2) at time t within the step \[N or N·m\].
    pub force: &'a dyn Fn(f64) -> [f64; 2],
}

/// Work counters of a stepper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Steps taken.
    pub steps: usize,
    /// Newton iterations (implicit) or right-hand-side evaluations (explicit).
    pub iterations: usize,
    /// Newton matrices formed (implicit) or rejected steps (explicit).
    pub jacobians: usize,
}

/// One integration step of `h` seconds from `s`.
pub trait Stepper {
    /// Integrates from `s` to `s.t + h`.
    fn step(
        &mut self,
        model: &Model,
        s: &State,
        h: f64,
        ctx: &StepContext,
    ) -> Result<State, StepError>;
    /// Forgets cached matrices (after a change of the free set).
    fn reset(&mut self);
    /// Rows 0 and 1 of M·Q̈ + C·Q̇ + D·Q̇ + K·Q − G at the state the last successful
    /// [`Stepper::step`] returned, if the stepper evaluated them there (the joint forces a
    /// prescribed motion needs); `None` otherwise.
    fn joint_rows(&self) -> Option<[f64; 2]> {
        None
    }
    /// The coefficient c of the local error estimate e ≈ c·h²·(a_{n+1} − a_n) of a step
    /// ([`super::control`]); `None` for a stepper that controls its own error inside a step.
    fn error_coefficient(&self) -> Option<f64> {
        None
    }
    /// Sets the per-coordinate tolerances of the stepper's Newton iteration for the following
    /// steps ([`NewtonTolerance`]); `None`: its fixed-step test.
    fn set_newton_tolerance(&mut self, _tolerance: Option<NewtonTolerance>) {}
    /// Work done so far.
    fn counters(&self) -> Counters;
    /// A short name for reports.
    fn name(&self) -> &'static str;
}
