//! The inverse solvers of `src/inverse/`: the paper's per-step bisection
//! ([`flexlink::inverse::bisection`]) and the whole-horizon Levenberg–Marquardt solve
//! ([`flexlink::inverse::horizon`]), each checked through the library and through
//! `flexlink inverse`, with the written forces replayed through `flexlink simulate`.

#[path = "../common/mod.rs"]
mod common;

mod bisection;
mod horizon;
