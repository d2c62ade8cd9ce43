//! The rigid robot: closed-form inverse kinematics and inverse dynamics (SPEC §1 "Rigid model",
//! "Rigid inverse kinematics"; the paper's inverse-dynamics step 1).
//!
//! The rigid robot is the flexible model with no elastic coordinates ([`crate::model::Model`]
//! with `elements = 0`): one code path, no second, hand-written rigid model.

pub mod ik;
pub mod inverse;

pub use ik::{IkError, JointState, inverse_kinematics, joint_state};
pub use inverse::{RigidRow, path_state, rigid_force, rigid_trajectory};
