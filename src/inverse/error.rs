//! Why an inverse computation stopped: the run's error ([`InverseError`]) and the zeros'
//! ([`ZerosError`], for [`super::zeros`]).

/// Why an inverse run stopped early.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum InverseError {
    /// The rigid IK left the workspace.
    #[error(transparent)]
    Ik(#[from] crate::rigid::IkError),
    /// The forward model failed.
    #[error(transparent)]
    Forward(#[from] crate::simulate::SimError),
    /// The zeros of the tip output could not be computed.
    #[error(transparent)]
    Zeros(#[from] ZerosError),
    /// The elastic response grew without bound.
    #[error("the elastic response diverged at t = {t} s (max |w| = {w} m exceeds L2 = {l2} m)", t = crate::expr::Short(*t), w = crate::expr::Short(*w), l2 = crate::expr::Short(*l2))]
    Diverged {
        /// Time \[s\].
        t: f64,
        /// Largest nodal deflection \[m\].
        w: f64,
        /// L2 \[m\].
        l2: f64,
    },
    /// The tip left the path by more than the robot's reach.
    #[error(
        "the tip left the path at t = {t} s (tip error {error} m exceeds the reach L1 + L2 = {reach} m)", t = crate::expr::Short(*t), error = crate::expr::Short(*error), reach = crate::expr::Short(*reach)
    )]
    LostPath {
        /// Time \[s\].
        t: f64,
        /// |Δχ| \[m\].
        error: f64,
        /// L1 + L2 \[m\].
        reach: f64,
    },
}

/// Why the zeros could not be computed.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ZerosError {
    /// The pose has no free coordinates to linearize on (the hub off link 2).
    #[error(transparent)]
    Model(crate::model::ModelError),
    /// The mass matrix on the free coordinates is singular.
    #[error("the mass matrix is singular at t = {t} s", t = crate::expr::Short(*t))]
    SingularMass {
        /// Time \[s\].
        t: f64,
    },
    /// The eigenvalue iteration did not converge.
    #[error("the zeros' eigenvalue iteration did not converge at t = {t} s", t = crate::expr::Short(*t))]
    Eigenvalues {
        /// Time \[s\].
        t: f64,
    },
    /// Γ = C·M⁻¹·E is singular: the tip does not respond to both joint forces directly.
    #[error(
        "the tip's response to the joint forces C·M⁻¹·E is singular at t = {t} s (relative degree above 2)",
        t = crate::expr::Short(*t)
    )]
    SingularGain {
        /// Time \[s\].
        t: f64,
    },
}
