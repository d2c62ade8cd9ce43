//! The inverse solvers of `src/inverse/`: the paper's per-step bisection
//! ([`flexlink::inverse::bisection`]), the whole-horizon Levenberg–Marquardt solve
//! ([`flexlink::inverse::horizon`]) and the stable inverse ([`flexlink::inverse::stable`], with
//! the zeros of [`flexlink::inverse::zeros`]), each checked through the library and through
//! `flexlink inverse`, with the written forces replayed through `flexlink simulate`.

#[path = "../common/mod.rs"]
mod common;

mod bisection;
mod horizon;
mod stable;
mod zeros;
