//! Runs composed from a resolved scene: the one place where a scene's settings become a
//! solver's input and a solver's outcome becomes rows, a summary and warnings. The binary
//! (`src/main.rs`) only parses arguments, calls [`command`] and writes what it returns; the
//! sweep, the stability suite and the tests call the same functions.
//!
//! - [`setup`]: settings derived from the scene (substeps, the inverse solvers' settings, a
//!   forward run's drive and start) and the timed runs of the sweep;
//! - [`command`]: what each command computes (`rigid`, `simulate`, `inverse`, `modes`), with
//!   its output checks (SPEC §4: finite and sane, or an error); the inverse command's one
//!   function per solver is `run/inverse.rs`, re-exported there;
//! - [`choice`]: the choices named at the edge ([`InverseSolver`], [`Interp`]);
//! - [`progress`]: how a long run reports its [`Progress`];
//! - [`error`]: why a run could not be set up ([`RunError`]).
//!
//! This file only declares the submodules and re-exports their items.

pub mod choice;
pub mod command;
pub mod error;
mod inverse;
pub mod progress;
pub mod setup;

pub use choice::{Interp, InverseSolver};
pub use error::RunError;
pub use progress::Progress;
pub use setup::*;
