//! The flexible robot's equations of motion (paper eqs. 2–4, 8–20; SPEC §1).
//!
//! M(Q)·Q̈ + C(Q,Q̇)·Q̇ + D·Q̇ + K·Q = F + G(Q), Q = \[q1, q2, u1, …, u_{2n+2}\] (size 2n+4; size 2
//! for `elements = 0`, the rigid robot).
//!
//! - [`mass`]: M(Q) = ∂²T/∂Q̇² and C·Q̇ (eq. 3) from num-dual differentiation of the kinematics
//!   inside the kinetic energy, element by element (linear cost in n);
//! - [`reference`](mod@reference): the same quantities as the literal num-dual Hessian of T and the literal eq. 3,
//!   slow, used to cross-check the fast path;
//! - K from the AD Hessian of the strain energy ([`crate::beam::stiffness`]);
//! - D = α·M(Q) + β·K (eq. 4), or α·M restricted to the elastic block (`damping.joints = false`);
//! - G(Q) = −∂P_g/∂Q, the generalized gravity force, only when the scene sets `gravity`.
//!
//! The model holds only what the scene needs: no payload, damping or gravity terms when the
//! scene has none, no elastic coordinates when `elements = 0` ([`crate::output::check::report`] lists them).

pub mod aligned;
pub mod link2;
pub mod mass;
pub mod reference;
pub mod stiffening;
pub mod system;

pub use crate::beam::quadrature::{LINK1_POINTS, LINK2_POINTS};
pub use system::{Model, ModelError, Rayleigh};
