//! The errors of an integration step, and the check that a state is finite.

use super::state::State;

/// Errors of a step, naming the time.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// Newton's method did not converge.
    #[error(
        "Newton did not converge at t = {t} s ({iterations} iterations, last correction {correction:.3e})", t = crate::expr::Short(*t)
    )]
    Newton {
        /// Time \[s\].
        t: f64,
        /// Iterations spent.
        iterations: usize,
        /// Size of the last displacement correction (scaled).
        correction: f64,
        /// Largest |r_i| on the free rows at the last iterate \[N or N·m\] (reported, not in
        /// the message).
        residual: f64,
    },
    /// The mass matrix on the free coordinates is not positive definite.
    #[error("the mass matrix is singular at t = {t} s", t = crate::expr::Short(*t))]
    SingularMass {
        /// Time \[s\].
        t: f64,
    },
    /// The explicit integrator failed (step size underflow, too many steps).
    #[error("explicit integrator failed at t = {t} s: {reason}", t = crate::expr::Short(*t))]
    Explicit {
        /// Time \[s\].
        t: f64,
        /// Its message.
        reason: String,
    },
    /// The state became NaN or infinite.
    #[error("the state is not finite at t = {t} s (coordinate {index})", t = crate::expr::Short(*t))]
    NonFinite {
        /// Time \[s\].
        t: f64,
        /// 0-based coordinate.
        index: usize,
    },
}

/// Checks that every entry of a state is finite.
pub(crate) fn check_finite(s: &State) -> Result<(), StepError> {
    for (i, x) in s.q.iter().chain(&s.v).enumerate() {
        if !x.is_finite() {
            return Err(StepError::NonFinite {
                t: s.t,
                index: i % s.q.len(),
            });
        }
    }
    Ok(())
}
