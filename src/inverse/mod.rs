//! Inverse dynamics of the flexible robot: the joint forces that make the tip follow χ(t).
//!
//! [`bisection`] is the paper's causal, step-by-step algorithm (My & Bien 2020, §"Inverse
//! dynamics analysis", steps 1–6; SPEC §2). [`horizon`] is the whole-horizon least-squares
//! inverse from the fixed start: all the held forces at once, by Levenberg–Marquardt.
//! [`stable`] is the stable (non-causal) inverse, `flexlink inverse`'s default: exact tracking
//! on \[0, T\] with pre- and post-actuation windows sized from the tip output's [`zeros`], on
//! the horizon solver's machinery.

pub mod bisection;
mod error;
pub mod horizon;
mod outcome;
pub mod replay;
pub mod stable;
pub mod zeros;

pub use error::InverseError;
pub use outcome::{ForceMaxima, InverseOutcome, InverseRow, on_path};
