//! The types a scene file is read into, beyond the robot ([`crate::robot`]): the time grid and
//! the solvers' settings, the start of a forward run, and the scene itself.

use crate::integrate::settings::Integration;
use crate::inverse::{bisection, horizon, stable};
use crate::robot::Robot;
use crate::time_grid::TimeGrid;
use crate::trajectory::{Drive, Trajectory};

/// `[solver]`: the time grid and, each apart, the settings of the integrator, of the paper's
/// algorithm and of the whole-horizon solver (SPEC §2, §3). Every name a scene gives is resolved
/// here into its enum; nothing downstream reads a setting as text.
///
/// `duration` and `steps` are required; every other key has the default its field states.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Solver {
    /// T: duration of the run \[s\], > 0
    pub duration: f64,
    /// m: number of time steps, Δt = T/m; 1 ≤ m ≤ 10⁷
    pub steps: usize,
    /// The forward integrator and its substeps.
    pub integration: Integration,
    /// The paper's algorithm (`inverse --solver bisection`).
    pub bisection: bisection::Params,
    /// The whole-horizon inverse (`inverse --solver horizon`).
    pub horizon: horizon::Params,
    /// The stable inverse (`inverse --solver stable`).
    pub stable: stable::Params,
}

impl Solver {
    /// Default ε \[m\].
    pub const DEFAULT_EPSILON: f64 = bisection::Params::DEFAULT_EPSILON;
    /// Default κ.
    pub const DEFAULT_KAPPA: f64 = bisection::Params::DEFAULT_KAPPA;
    /// Default iteration cap.
    pub const DEFAULT_MAX_ITERATIONS: usize = bisection::Params::DEFAULT_MAX_ITERATIONS;
    /// Default ρ∞.
    pub const DEFAULT_RHO_INF: f64 = Integration::DEFAULT_RHO_INF;

    /// A solver over `duration` \[s\] in `steps` steps with every other setting at its default.
    pub fn new(duration: f64, steps: usize) -> Solver {
        Solver {
            duration,
            steps,
            integration: Integration::default(),
            bisection: bisection::Params::default(),
            horizon: horizon::Params::default(),
            stable: stable::Params::default(),
        }
    }

    /// The time grid t_i = i·T/m.
    pub fn grid(&self) -> TimeGrid {
        TimeGrid::new(self.duration, self.steps)
    }

    /// Δt = T/m: the time step \[s\].
    pub fn dt(&self) -> f64 {
        self.grid().dt()
    }
}

/// `[initial]`: the joint state a forward simulation starts from (elastic coordinates start at
/// rest at zero).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Initial {
    /// (q1, q2): joint coordinates [m or rad by joint type]
    pub q: [f64; 2],
    /// (q̇1, q̇2): joint rates [m/s or rad/s]; default [0, 0]
    pub qd: [f64; 2],
}

/// A scene file, checked and resolved.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Scene {
    /// the file path (or the name given to [`Scene::from_str`]) that every error names
    pub source: String,
    /// the robot: joint types, links, payload, fixed angles, damping, gravity
    #[serde(flatten)]
    pub robot: Robot,
    /// the desired tip path χ(t), if any
    pub trajectory: Option<Trajectory>,
    /// the time grid and inverse-solver settings, if any
    pub solver: Option<Solver>,
    /// what drives a forward simulation, if anything
    pub drive: Option<Drive>,
    /// the joint state a forward simulation starts from, if given
    pub initial: Option<Initial>,
}
