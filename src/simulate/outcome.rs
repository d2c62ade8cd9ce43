//! What a forward run produces: its rows on the grid, its hub events, its work and energy
//! bookkeeping, and why it stopped if it did.

use super::error::SimError;
use crate::integrate::control::ControlStats;
use crate::integrate::{Counters, State};

/// One output row on the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// t \[s\].
    pub t: f64,
    /// (q1, q2).
    pub q: [f64; 2],
    /// (q̇1, q̇2).
    pub qd: [f64; 2],
    /// The joint forces held over (t_{i−1}, t_i] (prescribed motion: those it needs at t_i).
    pub f: [f64; 2],
    /// The tip χ \[m\].
    pub tip: [f64; 2],
    /// Tip flexural displacement u_{2n+1} \[m\].
    pub w_tip: f64,
    /// Tip slope u_{2n+2} \[rad\].
    pub slope_tip: f64,
    /// E = T + P \[J\].
    pub energy: f64,
}

/// A node entering or leaving the hub.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HubEvent {
    /// When \[s\].
    pub t: f64,
    /// Node index k (0-based); for the hub-aligned link 2, which captures or releases nodes
    /// 1…n together at d2 = d_min, the first of them (1).
    pub node: usize,
    /// Captured (true) or released.
    pub capture: bool,
    /// Energy removed \[J\] (0 for a release).
    pub energy: f64,
}

/// Everything a forward run produced.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Rows at t_i = i·T/m up to where the run stopped.
    pub rows: Vec<Row>,
    /// Work of the joint forces \[J\].
    pub work: f64,
    /// Energy dissipated by damping \[J\].
    pub dissipation: f64,
    /// Energy removed at hub captures \[J\].
    pub hub_work: f64,
    /// Hub events in time order.
    pub events: Vec<HubEvent>,
    /// Warnings (one line each, with times).
    pub warnings: Vec<String>,
    /// Integrator work.
    pub counters: Counters,
    /// What the step control did (`None` at fixed steps).
    pub control: Option<ControlStats>,
    /// The state reached last.
    pub last: State,
    /// Why the run stopped early, if it did.
    pub failure: Option<SimError>,
}

impl Outcome {
    /// An empty outcome of a run starting at `s`.
    pub fn starting_at(s: State) -> Outcome {
        Outcome {
            rows: vec![],
            work: 0.0,
            dissipation: 0.0,
            hub_work: 0.0,
            events: vec![],
            warnings: vec![],
            counters: Counters::default(),
            control: None,
            last: s,
            failure: None,
        }
    }
}
