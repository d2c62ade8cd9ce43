//! Whole runs set up from a scene, as the commands run them: the inverse solvers, forward runs
//! under the scene's drive or under the rigid feed-forward, with their wall time. Shared by
//! [`crate::sweep`], [`crate::suite`] and the golden tests.

use crate::integrate::{Method, auto_substeps};
use crate::inverse::{InverseOutcome, bisection, horizon};
use crate::model::Model;
use crate::rigid::{IkError, inverse_kinematics, path_state, rigid_trajectory};
use crate::scene::{Scene, Solver};
use crate::simulate::{Grid, JointDrive, Outcome, Simulation, forces::ForceInput};
use crate::trajectory::{Drive, Trajectory};
use std::time::Instant;

/// Why a run could not be set up, naming the scene file.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunError {
    /// The scene lacks a section the run needs.
    #[error("{file}: {what} needs a [{section}] section")]
    MissingSection {
        /// The scene file.
        file: String,
        /// The run that needs it.
        what: &'static str,
        /// The section.
        section: &'static str,
    },
    /// The rigid IK of the trajectory failed (a point outside the workspace, a singular pose).
    #[error("{file}: {source}")]
    Ik {
        /// The scene file.
        file: String,
        /// The IK error (names the time and the point).
        source: IkError,
    },
    /// `--solver horizon` with an integrator other than generalized-α.
    #[error(
        "{file}: key `solver.integrator`: `--solver horizon` linearizes the generalized-alpha step; `{name}` is not supported"
    )]
    HorizonIntegrator {
        /// The scene file.
        file: String,
        /// The integrator named.
        name: String,
    },
    /// `solver.horizon_regularization` names no known reference.
    #[error("{file}: key `solver.horizon_regularization`: unknown reference `{name}`")]
    HorizonRegularization {
        /// The scene file.
        file: String,
        /// The name given.
        name: String,
    },
    /// `solver.pre_actuation_start` names no known start.
    #[error("{file}: key `solver.pre_actuation_start`: unknown start `{name}`")]
    HorizonPreStart {
        /// The scene file.
        file: String,
        /// The name given.
        name: String,
    },
    /// `solver.step4` names no known reading.
    #[error("{file}: key `solver.step4`: unknown reading `{name}`")]
    Step4 {
        /// The scene file.
        file: String,
        /// The name given.
        name: String,
    },
}

/// The inverse solvers a run can use: one entry per solver, so a further solver is one more
/// variant here and one more arm in [`inverse`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InverseSolver {
    /// The paper's step-by-step bisection algorithm ([`bisection`]).
    Bisection,
    /// The whole-horizon least-squares inverse ([`horizon`]); `epsilon` does not apply.
    Horizon,
}

impl InverseSolver {
    /// Every inverse solver, in report order.
    pub const ALL: &'static [InverseSolver] = &[InverseSolver::Bisection, InverseSolver::Horizon];

    /// Its name on the command line and in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            InverseSolver::Bisection => "bisection",
            InverseSolver::Horizon => "horizon",
        }
    }
}

/// The scene's `[solver]` section, or an error naming the file.
pub fn solver<'a>(scene: &'a Scene, what: &'static str) -> Result<&'a Solver, RunError> {
    scene
        .solver
        .as_ref()
        .ok_or_else(|| RunError::MissingSection {
            file: scene.source.clone(),
            what,
            section: "solver",
        })
}

/// The scene's `[trajectory]` section, or an error naming the file.
pub fn trajectory<'a>(scene: &'a Scene, what: &'static str) -> Result<&'a Trajectory, RunError> {
    scene
        .trajectory
        .as_ref()
        .ok_or_else(|| RunError::MissingSection {
            file: scene.source.clone(),
            what,
            section: "trajectory",
        })
}

/// The rigid IK of the trajectory's start (zeros without a trajectory or outside the
/// workspace): where the automatic substep rule evaluates ω_max.
pub fn trajectory_start(scene: &Scene, model: &Model) -> [f64; 2] {
    scene
        .trajectory
        .as_ref()
        .and_then(|t| {
            inverse_kinematics(
                &model.geometry,
                scene.joints.branch,
                0.0,
                t.derivatives(0.0).0,
            )
            .ok()
        })
        .unwrap_or([0.0; 2])
}

/// Substeps per grid step of `steps` steps: the scene's `solver.substeps` if given, else the
/// automatic rule ([`auto_substeps`]) for generalized-α and 1 for the explicit method.
pub fn substeps(scene: &Scene, model: &Model, sv: &Solver, method: Method, steps: usize) -> usize {
    match (sv.substeps_given, method) {
        (true, _) => sv.substeps,
        (false, Method::GeneralizedAlpha { .. }) => auto_substeps(
            model,
            trajectory_start(scene, model),
            sv.duration / steps as f64,
        ),
        (false, _) => 1,
    }
}

/// The paper's algorithm's settings from the scene, with `steps` m and `epsilon` ε \[m\].
pub fn bisection_settings(
    scene: &Scene,
    model: &Model,
    steps: usize,
    epsilon: f64,
) -> Result<bisection::Settings, RunError> {
    let sv = solver(scene, "an inverse run")?;
    let step4 = bisection::Step4::from_name(&sv.step4).ok_or_else(|| RunError::Step4 {
        file: scene.source.clone(),
        name: sv.step4.clone(),
    })?;
    Ok(bisection::Settings {
        duration: sv.duration,
        steps,
        epsilon,
        kappa: sv.kappa,
        max_iterations: sv.max_iterations,
        step4,
        branch: scene.joints.branch,
        substeps: substeps(scene, model, sv, Method::from_solver(sv), steps),
    })
}

/// The whole-horizon solver's settings from the scene with `steps` m: substeps
/// `solver.horizon_substeps`, else [`horizon::default_substeps`] of the forward simulator's
/// choice ([`substeps`]) and Δt = T/m; λ, the reference, T_pre, the iteration cap and the
/// continuation from the scene's `horizon_*` keys and `pre_actuation`, else the solver's
/// defaults. Errors: no `[solver]`, an integrator other than generalized-α, an unknown
/// reference.
pub fn horizon_settings(
    scene: &Scene,
    model: &Model,
    steps: usize,
) -> Result<horizon::Settings, RunError> {
    let sv = solver(scene, "an inverse run")?;
    if let Some(name) = sv.integrator.as_deref() {
        if name != "generalized-alpha" {
            return Err(RunError::HorizonIntegrator {
                file: scene.source.clone(),
                name: name.to_string(),
            });
        }
    }
    let regularization = match sv.horizon_regularization.as_deref() {
        Some(name) => horizon::Regularization::from_name(name).ok_or_else(|| {
            RunError::HorizonRegularization {
                file: scene.source.clone(),
                name: name.to_string(),
            }
        })?,
        None => horizon::Regularization::DEFAULT,
    };
    let steps = steps.max(1);
    let automatic = substeps(scene, model, sv, Method::from_solver(sv), steps);
    Ok(horizon::Settings {
        duration: sv.duration,
        steps,
        branch: scene.joints.branch,
        substeps: sv
            .horizon_substeps
            .unwrap_or_else(|| horizon::default_substeps(automatic, sv.duration / steps as f64)),
        rho_inf: sv.rho_inf,
        lambda: sv.horizon_lambda.unwrap_or(horizon::DEFAULT_LAMBDA),
        regularization,
        pre_actuation: sv.pre_actuation.unwrap_or(0.0),
        pre_start: match sv.pre_actuation_start.as_deref() {
            Some(name) => {
                horizon::PreStart::from_name(name).ok_or_else(|| RunError::HorizonPreStart {
                    file: scene.source.clone(),
                    name: name.to_string(),
                })?
            }
            None => horizon::PreStart::DEFAULT,
        },
        max_iterations: sv
            .horizon_max_iterations
            .unwrap_or(horizon::DEFAULT_MAX_ITERATIONS),
        continuation: sv
            .horizon_continuation
            .unwrap_or(horizon::DEFAULT_CONTINUATION),
    })
}

/// An inverse run of `solver` on the scene with `steps` m and `epsilon` ε \[m\] (the rest of
/// the settings from the scene), and its wall time \[s\].
pub fn inverse(
    scene: &Scene,
    model: &Model,
    solver_kind: InverseSolver,
    steps: usize,
    epsilon: f64,
) -> Result<(InverseOutcome, f64), RunError> {
    let traj = trajectory(scene, "an inverse run")?;
    let sv = solver(scene, "an inverse run")?;
    match solver_kind {
        InverseSolver::Bisection => {
            let settings = bisection_settings(scene, model, steps, epsilon)?;
            let start = Instant::now();
            let o = bisection::solve(model, traj, settings, Method::from_solver(sv), &mut |_| {});
            Ok((o, start.elapsed().as_secs_f64()))
        }
        InverseSolver::Horizon => {
            let settings = horizon_settings(scene, model, steps)?;
            let start = Instant::now();
            let h = horizon::solve(model, traj, settings, &mut |_, _| {});
            Ok((h.inverse, start.elapsed().as_secs_f64()))
        }
    }
}

/// Grid times at which the rigid feed-forward table is sampled: fine enough that its linear
/// interpolation is smooth on every grid a sweep uses.
pub const FEEDFORWARD_STEPS: usize = 3200;

/// The drive of a forward run: the scene's `[drive]` if it has one, else the rigid inverse
/// dynamics of its trajectory (the paper's step 1, open loop) sampled at
/// [`FEEDFORWARD_STEPS`] steps and interpolated linearly, so every grid sees the same
/// continuous force f^r(t) \[N or N·m\].
pub fn forward_drive(scene: &Scene, model: &Model) -> Result<JointDrive, RunError> {
    match &scene.drive {
        Some(Drive::Forces { f1, f2 }) => Ok(JointDrive::Forces(ForceInput::Expr([
            f1.clone(),
            f2.clone(),
        ]))),
        Some(Drive::Motion { q1, q2 }) => Ok(JointDrive::Motion([q1.clone(), q2.clone()])),
        None => {
            let traj = trajectory(scene, "a forward run without [drive]")?;
            let sv = solver(scene, "a forward run")?;
            let rows = rigid_trajectory(
                &model.rigid(),
                traj,
                scene.joints.branch,
                sv.duration,
                FEEDFORWARD_STEPS,
            )
            .map_err(|e| RunError::Ik {
                file: scene.source.clone(),
                source: e,
            })?;
            Ok(JointDrive::Forces(ForceInput::Table {
                t: rows.iter().map(|r| r.t).collect(),
                f: rows.iter().map(|r| r.f).collect(),
                linear: true,
            }))
        }
    }
}

/// The joint state (q, q̇) a forward run starts from: `[initial]`, else the rigid IK of the
/// trajectory's start, else rest at zero (SPEC §3).
pub fn forward_start(scene: &Scene, model: &Model) -> Result<([f64; 2], [f64; 2]), RunError> {
    match (&scene.initial, &scene.trajectory) {
        (Some(i), _) => Ok((i.q, i.qd)),
        (None, Some(t)) => {
            let st = path_state(&model.geometry, scene.joints.branch, t, 0.0).map_err(|e| {
                RunError::Ik {
                    file: scene.source.clone(),
                    source: e,
                }
            })?;
            Ok((st.q, st.qd))
        }
        (None, None) => Ok(([0.0; 2], [0.0; 2])),
    }
}

/// A forward run of the scene under `drive` with `method` on a grid of `steps` steps of
/// `substeps` integrator steps each, and its wall time \[s\] (the run alone).
pub fn forward(
    scene: &Scene,
    model: &Model,
    drive: &JointDrive,
    method: Method,
    steps: usize,
    substeps: usize,
) -> Result<(Outcome, f64), RunError> {
    let sv = solver(scene, "a forward run")?;
    let (q0, qd0) = forward_start(scene, model)?;
    let grid = Grid {
        duration: sv.duration,
        steps,
        substeps,
    };
    let mut stepper = method.stepper();
    let start = Instant::now();
    let o = Simulation::new(model, drive).run(stepper.as_mut(), grid, q0, qd0, &mut |_| {});
    Ok((o, start.elapsed().as_secs_f64()))
}

/// The short name of why a run stopped, for tables and CSV cells (no commas): `diverged`,
/// `lost-path`, `ik`, `newton`, `singular-mass`, `explicit`, `non-finite`, `out-of-link`,
/// `singular-initial`. A new error variant must get its own name here (no catch-all).
pub fn inverse_stop_kind(e: &crate::inverse::InverseError) -> &'static str {
    use crate::inverse::InverseError as E;
    match e {
        E::Ik(_) => "ik",
        E::Forward(f) => forward_stop_kind(f),
        E::Diverged { .. } => "diverged",
        E::LostPath { .. } => "lost-path",
    }
}

/// The short name of why a forward run stopped (see [`inverse_stop_kind`]).
pub fn forward_stop_kind(e: &crate::simulate::SimError) -> &'static str {
    use crate::integrate::StepError as S;
    use crate::simulate::SimError as E;
    match e {
        E::Step(S::Newton { .. }) => "newton",
        E::Step(S::SingularMass { .. }) => "singular-mass",
        E::Step(S::Explicit { .. }) => "explicit",
        E::Step(S::NonFinite { .. }) => "non-finite",
        E::OutOfLink { .. } => "out-of-link",
        E::SingularInitial => "singular-initial",
        E::Drive(_) => "drive",
    }
}

/// The scene with link 2 divided into `elements` elements instead (the rest unchanged).
pub fn with_elements(scene: &Scene, elements: usize) -> Scene {
    let mut s = scene.clone();
    s.link2.elements = elements;
    s
}
