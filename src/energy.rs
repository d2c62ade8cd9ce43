//! The kinetic energy T(Q, Q̇), evaluated directly (paper eqs. 8, 16, 17; SPEC §1).
//!
//! T is defined in [`crate::model::reference`], beside the reference mass matrix and C·Q̇ that
//! differentiate it; this module is its public name. The model's fast path
//! ([`crate::model::mass`]) is held against it.

pub use crate::model::reference::{REFERENCE_POINTS, kinetic_energy};
