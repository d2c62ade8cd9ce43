#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Index loops over matrix entries read as the formulas do.
#![allow(clippy::needless_range_loop)]

pub mod ad;
pub mod beam;
pub mod boundary;
#[cfg(feature = "cli")]
pub mod cli;
pub mod dynamics;
pub mod energy;
pub mod expr;
pub mod integrate;
pub mod inverse;
pub mod kinematics;
pub mod model;
pub mod modes;
pub mod output;
pub mod paper;
#[cfg(feature = "python")]
mod python;
pub mod rigid;
pub mod robot;
pub mod run;
pub mod scene;
pub mod simulate;
pub mod suite;
pub mod sweep;
pub mod time_grid;
pub mod trajectory;
pub mod validate;
