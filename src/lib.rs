#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod ad;
pub mod beam;
pub mod boundary;
pub mod energy;
pub mod kinematics;
pub mod model;
pub mod modes;
#[path = "scene_stub.rs"]
pub mod scene;
