//! Why a forward run stopped early.

use crate::expr::EvalError;
use crate::integrate::StepError;

/// Why a run stopped early.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The integrator failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// d2 > L2: the hub ran out of link.
    #[error("the hub ran out of link at t = {t} s (d2 = {d2} m > L2)", t = crate::expr::Short(*t), d2 = crate::expr::Short(*d2))]
    OutOfLink {
        /// Time \[s\].
        t: f64,
        /// d2 \[m\].
        d2: f64,
    },
    /// The initial accelerations could not be solved for.
    #[error("singular mass matrix at the initial state")]
    SingularInitial,
    /// A drive expression (`drive.f1`, ..., `drive.q2`) is not finite at a time the run
    /// evaluates it; the run stops there.
    #[error(transparent)]
    Drive(#[from] EvalError),
    /// The step controller reached its limit of steps.
    #[error("the step control took {steps} steps by t = {t} s, its limit: the motion is not resolvable at solver.rtol = {rtol}; raise solver.rtol or set solver.substeps", t = crate::expr::Short(*t), rtol = crate::expr::Short(*rtol))]
    StepLimit {
        /// Time \[s\].
        t: f64,
        /// Steps taken.
        steps: usize,
        /// The tolerance.
        rtol: f64,
    },
}
