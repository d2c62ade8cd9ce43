//! The types a scene file is read into, beyond the robot ([`crate::robot`]): the time grid and
//! the solvers' settings, the start of a forward run, and the scene itself.

use crate::integrate::settings::Integration;
use crate::robot::Robot;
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
    pub bisection: Bisection,
    /// The whole-horizon inverse (`inverse --solver horizon`).
    pub horizon: Horizon,
    /// The stable inverse (`inverse --solver stable`).
    pub stable: Stable,
}

/// `solver.epsilon`, `kappa`, `max_iterations`, `step4`: the paper's algorithm (SPEC §2).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Bisection {
    /// ε: tolerance on the tip error δ \[m\], > 0; default 1e-6
    pub epsilon: f64,
    /// κ: gain of the force update F^U = F^r + κ·ΔF \[1\], > 0; default 3
    pub kappa: f64,
    /// Cap on the bisection iterations per step, 1 ≤ cap ≤ 10⁵; default 60
    pub max_iterations: usize,
    /// The reading of the paper's step 4; default `"rigid-delta"`
    pub step4: crate::inverse::bisection::Step4,
}

/// `solver.horizon_*`, `pre_actuation`, `pre_actuation_start`: the whole-horizon inverse
/// (`crate::inverse::horizon`). Each absent key takes the solver's default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Horizon {
    /// λ: weight of the force penalty \[1\], ≥ 0; default `horizon::DEFAULT_LAMBDA`
    pub lambda: f64,
    /// Levenberg–Marquardt iteration cap per phase, 1 ≤ cap ≤ 10⁵; default
    /// `horizon::DEFAULT_MAX_ITERATIONS`
    pub max_iterations: usize,
    /// Continuation windows W, 1 ≤ W ≤ 1000; default `horizon::DEFAULT_CONTINUATION`
    pub continuation: usize,
    /// Reference of the force penalty; default `Regularization::DEFAULT`
    pub regularization: crate::inverse::horizon::Regularization,
    /// Generalized-α substeps per grid step of the solver's own integration, 1 ≤ substeps ≤
    /// 10⁵; absent: `horizon::default_substeps` of the forward run's choice
    pub substeps: Option<usize>,
    /// T_pre: time before t = 0 over which the joints are pre-actuated \[s\], ≥ 0; default 0
    pub pre_actuation: f64,
    /// Where a pre-actuated solve starts; default `PreStart::DEFAULT`
    pub pre_start: crate::inverse::horizon::PreStart,
}

/// `solver.pre_actuation`, `post_actuation`, `stable_*`: the stable inverse
/// (`crate::inverse::stable`). Each absent key takes the solver's default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Stable {
    /// T_pre \[s\], ≥ 0; absent: from the zeros
    pub pre_actuation: Option<f64>,
    /// T_post \[s\], ≥ 0; absent: from the zeros
    pub post_actuation: Option<f64>,
    /// Generalized-α substeps per grid step, 1 ≤ substeps ≤ 10⁵; absent:
    /// `stable::default_substeps` of the forward run's choice
    pub substeps: Option<usize>,
    /// λ of the force-increment penalty \[1\], ≥ 0; default `stable::DEFAULT_LAMBDA`
    pub lambda: f64,
    /// Iteration cap, 1 ≤ cap ≤ 10⁵; default `stable::DEFAULT_MAX_ITERATIONS`
    pub max_iterations: usize,
}

impl Solver {
    /// Default ε \[m\].
    pub const DEFAULT_EPSILON: f64 = 1e-6;
    /// Default κ.
    pub const DEFAULT_KAPPA: f64 = 3.0;
    /// Default iteration cap.
    pub const DEFAULT_MAX_ITERATIONS: usize = 60;
    /// Default ρ∞.
    pub const DEFAULT_RHO_INF: f64 = Integration::DEFAULT_RHO_INF;

    /// A solver over `duration` \[s\] in `steps` steps with every other setting at its default.
    pub fn new(duration: f64, steps: usize) -> Solver {
        use crate::inverse::horizon;
        Solver {
            duration,
            steps,
            integration: Integration::default(),
            bisection: Bisection {
                epsilon: Solver::DEFAULT_EPSILON,
                kappa: Solver::DEFAULT_KAPPA,
                max_iterations: Solver::DEFAULT_MAX_ITERATIONS,
                step4: crate::inverse::bisection::Step4::RigidDelta,
            },
            horizon: Horizon {
                lambda: horizon::DEFAULT_LAMBDA,
                max_iterations: horizon::DEFAULT_MAX_ITERATIONS,
                continuation: horizon::DEFAULT_CONTINUATION,
                regularization: horizon::Regularization::DEFAULT,
                substeps: None,
                pre_actuation: 0.0,
                pre_start: horizon::PreStart::DEFAULT,
            },
            stable: Stable {
                pre_actuation: None,
                post_actuation: None,
                substeps: None,
                lambda: crate::inverse::stable::DEFAULT_LAMBDA,
                max_iterations: crate::inverse::stable::DEFAULT_MAX_ITERATIONS,
            },
        }
    }

    /// Δt = T/m: the time step \[s\].
    pub fn dt(&self) -> f64 {
        self.duration / self.steps as f64
    }

    /// t_i = i·Δt \[s\] for i = 0..=m (m + 1 values, the last exactly T).
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        (0..=self.steps).map(move |i| {
            if i == self.steps {
                self.duration
            } else {
                i as f64 * self.dt()
            }
        })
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
