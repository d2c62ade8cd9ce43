//! What the commands print: the resolved-model report and the matrices JSON (SPEC §4).
//! Serialization only; the binary writes it out.

pub mod check;
pub mod matrices;
pub mod plots;
