//! Forward dynamics on the solver grid (`flexlink simulate`; SPEC §3 `[drive]`, §4).
//!
//! Joint forces (expressions or a table) or prescribed joint motions drive the flexible model;
//! the chosen [`Stepper`](crate::integrate::Stepper) advances it, with steps chosen by accuracy
//! ([`Grid::control`], [`crate::integrate::control`]: equal steps within each grid interval,
//! ending on its grid time) or `substeps` fixed steps per grid step. For a P joint 2 the hub
//! is an event: a node enters or leaves the hub at the time d2 crosses L2 − k·le, located inside
//! the step by the Illinois method on the step length (not snapped to the grid); a captured
//! node's displacement, slope and their rates are set to zero and the energy this removes is
//! booked as hub work; a released node starts free from rest at zero. After an event the
//! integrator restarts from consistent accelerations.
//!
//! Energy accounting: E(t) − E(0) = W_joints − W_damping − W_hub, with W_joints the work of the
//! joint forces (exact for a zero-order hold, trapezoidal otherwise), W_damping = ∫Q̇ᵀDQ̇ dt
//! (trapezoidal) and W_hub the energy removed at captures. A completed run whose balance is off
//! by more than [`ENERGY_BALANCE_WARNING`] of its energy scale carries a warning naming the
//! time ([`energy_balance_warning`]): the step does not resolve the motion.
//!
//! Files: `simulation.rs` (the driver [`Simulation`] and its state), `run.rs` (a forward run
//! over the grid), `step.rs` (steps to a target time and their acceptance), [`events`] (hub
//! events: their detection and the Illinois root finder), `clamp.rs` (the hub clamp and a hub
//! event applied), `restart.rs` (consistent accelerations), `ledger.rs` (work and dissipation),
//! `trial.rs` (the inverse solvers' trials), `warnings.rs` (a run's warnings), `grid.rs`,
//! `drive.rs`, `outcome.rs`, `error.rs`, [`forces`] (joint forces from expressions or a table).

mod clamp;
mod drive;
mod error;
pub mod events;
pub mod forces;
mod grid;
mod ledger;
mod outcome;
mod restart;
mod run;
mod simulation;
mod step;
mod trial;
mod warnings;

pub use drive::JointDrive;
pub use error::SimError;
pub use events::{EVENT_TOLERANCE, RELEASE_MARGIN};
pub use grid::Grid;
pub use outcome::{HubEvent, Outcome, Row};
pub use simulation::Simulation;
pub use step::{MAX_HALVINGS, MAX_INCREMENT};
pub use trial::Trial;
pub(crate) use warnings::raise_link2_rate;
pub use warnings::{
    ENERGY_BALANCE_WARNING, control_warnings, energy_balance_warning, link2_rate,
    spin_softening_warning, unresolved_modes_warning,
};
