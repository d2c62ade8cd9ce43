//! Why a run could not be set up or was refused (SPEC §4): one line naming the scene file.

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
    #[error("{file}: {cause}")]
    Ik {
        /// The scene file.
        file: String,
        /// The IK error (names the time and the point).
        cause: IkError,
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
