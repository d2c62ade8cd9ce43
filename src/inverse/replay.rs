//! The self-check of an inverse run: its written forces replayed with the integration refined.
//!
//! A run's rows report the tip of the solver's own integration under its held forces. An
//! outside model that integrates the same forces accurately sees the exact tip instead; the two
//! differ by the integration error of the run. Replaying the rows' forces (the zero-order hold
//! of SPEC §2, row i held over (t_{i−1}, t_i]) from the run's initial state with
//! [`REFINE`]× the substeps and comparing the tips estimates that error: for the second-order
//! generalized-α method, the refined replay's own error is a quarter of the run's, so the
//! difference is about ¾ of the run's error. A run whose steps were chosen by accuracy
//! (`solver.rtol`) is replayed at rtol/[`REFINE`]² (the tolerance is per unit time, so
//! h² ∝ rtol: the steps halved, the error quartered, as at fixed steps).

use super::bisection::Settings;
use super::outcome::InverseOutcome;
use crate::integrate::{Method, State};
use crate::model::Model;
use crate::rigid::rigid_trajectory;
use crate::simulate::{Grid, JointDrive, SimError, Simulation, forces::ForceInput};
use crate::trajectory::Trajectory;

/// The refinement of the substeps of both inverse solvers' self-checks: 2 (the step halved).
pub const REFINE: usize = 2;

/// A refined-replay tip difference above this fraction of the robot's reach (1e-3: 1 mm on
/// Table 2's 1 m arms, about 1e-3 of their paths' size and half the horizon issue's 2 mm
/// target) is worth a warning: the rows are then not what the forces do to that accuracy
/// (for the horizon solver: its solution relies on integration error). Used by both inverse
/// solvers' self-checks.
pub const SELF_CHECK_WARNING: f64 = 1e-3;

/// Why the self-check could not be made.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ReplayError {
    /// The initial state (rigid inverse kinematics at t = 0).
    #[error("the initial state: {0}")]
    Start(String),
    /// The refined forward run stopped.
    #[error("{0}")]
    Forward(SimError),
}

/// A self-check's figures over the written rows \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// max_i |χ^C(t_i) − χ^refined(t_i)|: the run against the refined replay.
    pub difference: f64,
    /// max_i |χ(t_i) − χ^refined(t_i)|: the refined replay against the path.
    pub tip_error: f64,
}

/// The self-check of `o`, a run of the paper's algorithm with `settings` (its grid T/m,
/// branch and substeps): the run's forces held per grid step and integrated from its initial
/// state (rigid IK of `trajectory` at t = 0, elastic coordinates at rest) with `method` at
/// [`REFINE`]× its substeps, against the run's rows and against the path. Zeros for a run with
/// no step.
pub fn refined_difference(
    model: &Model,
    o: &InverseOutcome,
    trajectory: &Trajectory,
    settings: &Settings,
    method: Method,
) -> Result<Refined, ReplayError> {
    let (duration, steps, substeps) = (settings.duration, settings.steps, settings.substeps);
    let written = o.rows.len().saturating_sub(1);
    if written == 0 {
        return Ok(Refined {
            difference: 0.0,
            tip_error: 0.0,
        });
    }
    let dt = crate::time_grid::TimeGrid::new(duration, steps).dt();
    let start = rigid_trajectory(&model.rigid(), trajectory, settings.branch, dt, 1)
        .map_err(|e| ReplayError::Start(e.to_string()))?;
    let table = ForceInput::Table {
        t: o.rows.iter().map(|r| r.t).collect(),
        f: o.rows.iter().map(|r| r.f).collect(),
        linear: false,
    };
    let drive = JointDrive::Forces(table);
    let mut sim = Simulation::new(model, &drive);
    let mut s = State::zeros(model.dofs());
    s.q[..2].copy_from_slice(&start[0].state.q);
    s.v[..2].copy_from_slice(&start[0].state.qd);
    let grid = Grid {
        duration: if written == steps {
            duration
        } else {
            o.rows[written].t
        },
        steps: written,
        substeps: REFINE * substeps.max(1),
        control: settings
            .control
            .map(|c| crate::integrate::control::Control {
                rtol: c.rtol / (REFINE * REFINE) as f64,
            }),
        before: 0,
        after: 0,
    };
    let mut stepper = method.stepper();
    let run = sim.run_from(stepper.as_mut(), grid, s, &mut |_| {});
    if let Some(e) = run.failure {
        return Err(ReplayError::Forward(e));
    }
    let gap = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let pairs = o.rows.iter().zip(&run.rows);
    Ok(Refined {
        difference: pairs
            .clone()
            .map(|(a, b)| gap(a.tip, b.tip))
            .fold(0.0, f64::max),
        tip_error: pairs
            .map(|(a, b)| gap(trajectory.derivatives(a.t).0, b.tip))
            .fold(0.0, f64::max),
    })
}
