//! Time integration of the equations of motion (paper eq. 2) over one step.
//!
//! Two seams implement [`Stepper`]:
//! - [`generalized_alpha`]: the implicit generalized-α method of Chung & Hulbert (1993) in the
//!   form of Arnold & Brüls (2007) (equilibrium at t_{n+1}), second order, with user-set
//!   spectral radius ρ∞ — the method for the stiff elastic coordinates;
//! - [`explicit`]: an explicit adaptive Dormand–Prince 5(4) (`ode_solvers::Dopri5`), a
//!   high-accuracy reference for non-stiff cross-checks.
//!
//! [`control`] chooses generalized-α's steps by its local error estimate (`solver.rtol`);
//! [`newton`] solves its implicit equations (the convergence test, the refresh of the Newton
//! matrix, Broyden's updates); [`arrowhead`] factors and solves its Newton matrix.
//!
//! A step knows which coordinates are unknown ([`StepContext::free`]); every other coordinate
//! is given by [`StepContext::fixed`] (clamped elastic coordinates at zero, or joints with a
//! prescribed motion).
//!
//! Files: [`state`] (the state at one time), [`error`] (a step's errors), [`stepper`] (the
//! seam), [`method`] (which stepper a scene asks for), [`substeps`] (the automatic substep
//! rule).

pub mod arrowhead;
mod broyden;
pub mod control;
pub mod error;
pub mod explicit;
pub mod generalized_alpha;
pub mod method;
pub mod newton;
mod predictor;
pub mod settings;
pub mod state;
pub mod stepper;
pub mod substeps;

pub use error::StepError;
pub use method::Method;
pub use state::State;
pub use stepper::{Counters, Fixed, StepContext, Stepper};
pub use substeps::{MAX_AUTO_SUBSTEPS, MAX_H_OMEGA, auto_substeps, highest_frequency};
