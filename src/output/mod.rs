//! What the commands write and print (SPEC §4): the CSV tables ([`rows`]), the inverse
//! summary ([`summary`]), the resolved-model report ([`check`]), the matrices JSON
//! ([`matrices`]), the figures ([`plots`]), and the safe writing of files ([`mod@file`]).
//! Serialization only; the binary decides where it goes.

pub mod check;
pub mod file;
pub mod matrices;
pub mod plots;
pub mod rows;
pub mod summary;
