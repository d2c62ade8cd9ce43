//! Runs composed from a resolved scene: the one place where a scene's settings become a
//! solver's input and a solver's outcome becomes rows, a summary and warnings. The binary
//! (`src/main.rs`) only parses arguments, calls [`command`] and writes what it returns; the
//! sweep, the stability suite and the tests call the same functions.
//!
//! - [`setup`]: settings derived from the scene (substeps, the inverse solvers' settings, a
//!   forward run's drive and start) and the timed runs of the sweep;
//! - [`command`]: what each command computes (`rigid`, `simulate`, `inverse`, `modes`), with
//!   its output checks (SPEC §4: finite and sane, or an error).

pub mod command;
pub mod setup;

pub use setup::*;

use crate::rigid::IkError;

/// Why a run could not be set up, naming the scene file.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunError {
    /// The scene lacks a section the run needs.
    #[error("{file}: {what} needs a [{section}] section")]
    MissingSection {
        /// The scene file.
        file: String,
        /// The run that needs it.
        what: &'static str,
        /// The section.
        section: &'static str,
    },
    /// The rigid IK of the trajectory failed (a point outside the workspace, a singular pose).
    #[error("{file}: {source}")]
    Ik {
        /// The scene file.
        file: String,
        /// The IK error (names the time and the point).
        source: IkError,
    },
    /// `--solver stable` or `horizon` with an integrator other than generalized-α.
    #[error(
        "{file}: key `solver.integrator`: `--solver stable` and `--solver horizon` linearize the generalized-alpha step; `{name}` is not supported"
    )]
    HorizonIntegrator {
        /// The scene file.
        file: String,
        /// The integrator named.
        name: &'static str,
    },
    /// A forces table read for a replay.
    #[error(transparent)]
    Forces(#[from] crate::simulate::forces::ForcesError),
    /// A request that the command's options make impossible (one line, naming the option).
    #[error("{0}")]
    Request(String),
}

/// The inverse solvers a run can use: one entry per solver, so a further solver is one more
/// variant here and one more arm in [`setup::inverse`] and [`command::inverse`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum InverseSolver {
    /// The paper's step-by-step bisection algorithm ([`crate::inverse::bisection`]).
    Bisection,
    /// The whole-horizon least-squares inverse from the fixed start
    /// ([`crate::inverse::horizon`]); `epsilon` does not apply.
    Horizon,
    /// The stable inverse with pre- and post-actuation ([`crate::inverse::stable`]): the
    /// default of `flexlink inverse` (SPEC §2), the one that tracks the tip exactly on the
    /// paper's scenes; `epsilon` does not apply.
    #[default]
    Stable,
}

impl InverseSolver {
    /// Every inverse solver, in report order.
    pub const ALL: &'static [InverseSolver] = &[
        InverseSolver::Bisection,
        InverseSolver::Horizon,
        InverseSolver::Stable,
    ];

    /// Its name on the command line and in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            InverseSolver::Bisection => "bisection",
            InverseSolver::Horizon => "horizon",
            InverseSolver::Stable => "stable",
        }
    }

    /// The solver of that name.
    pub fn from_name(name: &str) -> Option<InverseSolver> {
        InverseSolver::ALL
            .iter()
            .copied()
            .find(|s| s.name() == name)
    }
}
