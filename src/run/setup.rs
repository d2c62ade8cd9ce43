//! A run's settings derived from the resolved scene: the substeps, the inverse solvers'
//! settings, a forward run's drive and start; and the timed runs that [`crate::sweep`],
//! [`crate::suite`] and the golden tests make.

use super::choice::InverseSolver;
use super::error::RunError;
use crate::integrate::control::Control;
use crate::integrate::settings::Integrator;
use crate::integrate::{Method, auto_substeps};
use crate::inverse::{InverseOutcome, bisection, horizon, stable};
use crate::model::Model;
use crate::rigid::{path_state, rigid_trajectory};
use crate::scene::{Scene, Solver};
use crate::simulate::{Grid, JointDrive, Outcome, Simulation, forces::ForceInput};
use crate::time_grid::TimeGrid;
use crate::trajectory::{Drive, Trajectory};
use std::time::Instant;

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

/// Where the automatic substep rule evaluates ω_max: the rigid IK of the trajectory's start
/// (where an inverse solve starts, so that `simulate` replays an inverse output with the
/// substeps it ran with), else q = 0 — also for a scene with `[initial]`, whose golden
/// results were computed so.
pub fn substep_pose(scene: &Scene, model: &Model) -> [f64; 2] {
    let ik = scene.trajectory.as_ref().and_then(|t| {
        crate::rigid::inverse_kinematics(
            &model.geometry,
            scene.robot.joints.branch,
            0.0,
            t.derivatives(0.0).0,
        )
        .ok()
    });
    ik.unwrap_or([0.0; 2])
}

/// Substeps per grid step of `steps` steps: the scene's `solver.substeps` if given, else the
/// automatic rule ([`auto_substeps`] at [`substep_pose`]) for generalized-α and 1 for the
/// explicit method (its own step control runs inside each step).
pub fn substeps(scene: &Scene, model: &Model, sv: &Solver, steps: usize) -> usize {
    match (sv.integration.substeps, sv.integration.method) {
        (Some(k), _) => k,
        (None, Integrator::GeneralizedAlpha) => auto_substeps(
            model,
            substep_pose(scene, model),
            TimeGrid::new(sv.duration, steps).dt(),
        ),
        (None, Integrator::Dopri5) => 1,
    }
}

/// How a forward run of the scene chooses its steps: by accuracy at `solver.rtol`
/// ([`crate::integrate::control`]) for generalized-α without `solver.substeps`; `None` (fixed
/// steps, [`substeps`]) when the scene sets `solver.substeps` or names the explicit method.
pub fn control(sv: &Solver) -> Option<Control> {
    match (sv.integration.substeps, sv.integration.method) {
        (None, Integrator::GeneralizedAlpha) => Some(Control {
            rtol: sv.integration.controlled_rtol(),
        }),
        _ => None,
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
    let params = bisection::Params {
        epsilon,
        ..sv.bisection
    };
    Ok(bisection::Settings::new(
        TimeGrid::new(sv.duration, steps),
        scene.robot.joints.branch,
        &params,
        substeps(scene, model, sv, steps),
        control(sv),
    ))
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
    let sv = linearized_solver(scene)?;
    let steps = steps.max(1);
    Ok(horizon::Settings::new(
        TimeGrid::new(sv.duration, steps),
        scene.robot.joints.branch,
        sv.integration.rho_inf,
        substeps(scene, model, sv, steps),
        &sv.horizon,
    ))
}

/// The scene's `[solver]` for a solver that linearizes the generalized-α step (the horizon
/// and the stable inverse); an error for another integrator.
fn linearized_solver(scene: &Scene) -> Result<&Solver, RunError> {
    let sv = solver(scene, "an inverse run")?;
    if sv.integration.method != Integrator::GeneralizedAlpha {
        return Err(RunError::HorizonIntegrator {
            file: scene.source.clone(),
            name: sv.integration.method.name(),
        });
    }
    Ok(sv)
}

/// The stable inverse's settings of the scene for `steps` m: the `[solver]` keys, else the
/// defaults. Errors: no `[solver]`, an integrator other than generalized-α.
pub fn stable_settings(
    scene: &Scene,
    model: &Model,
    steps: usize,
) -> Result<stable::Settings, RunError> {
    let sv = linearized_solver(scene)?;
    let steps = steps.max(1);
    Ok(stable::Settings::new(
        TimeGrid::new(sv.duration, steps),
        scene.robot.joints.branch,
        sv.integration.rho_inf,
        substeps(scene, model, sv, steps),
        &sv.stable,
    ))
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
            let o = bisection::solve(
                model,
                traj,
                settings,
                Method::from_settings(&sv.integration),
                &mut |_| {},
            );
            Ok((o, start.elapsed().as_secs_f64()))
        }
        InverseSolver::Horizon => {
            let settings = horizon_settings(scene, model, steps)?;
            let start = Instant::now();
            let h = horizon::solve(model, traj, settings, &mut |_, _| {});
            Ok((h.inverse, start.elapsed().as_secs_f64()))
        }
        InverseSolver::Stable => {
            let settings = stable_settings(scene, model, steps)?;
            let start = Instant::now();
            let o = match stable::solve(model, traj, settings, &mut |_, _| {}) {
                Ok(o) => o.horizon.inverse,
                Err(e) => InverseOutcome {
                    failure: Some(e),
                    ..InverseOutcome::empty()
                },
            };
            Ok((o, start.elapsed().as_secs_f64()))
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
                scene.robot.joints.branch,
                sv.duration,
                FEEDFORWARD_STEPS,
            )
            .map_err(|e| RunError::Ik {
                file: scene.source.clone(),
                cause: e,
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
            let st =
                path_state(&model.geometry, scene.robot.joints.branch, t, 0.0).map_err(|e| {
                    RunError::Ik {
                        file: scene.source.clone(),
                        cause: e,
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
    forward_stepping(scene, model, drive, method, steps, substeps, None)
}

/// [`forward`] with its steps chosen by accuracy at `control` where that is `Some` (then
/// `substeps` is unused).
pub fn forward_stepping(
    scene: &Scene,
    model: &Model,
    drive: &JointDrive,
    method: Method,
    steps: usize,
    substeps: usize,
    control: Option<Control>,
) -> Result<(Outcome, f64), RunError> {
    let sv = solver(scene, "a forward run")?;
    let (q0, qd0) = forward_start(scene, model)?;
    let grid = Grid {
        duration: sv.duration,
        steps,
        substeps,
        control,
        before: 0,
        after: 0,
    };
    let mut stepper = method.stepper();
    let start = Instant::now();
    let o = Simulation::new(model, drive).run(stepper.as_mut(), grid, q0, qd0, &mut |_| {});
    Ok((o, start.elapsed().as_secs_f64()))
}

/// The short name of why a run stopped, for tables and CSV cells (no commas): `diverged`,
/// `lost-path`, `ik`, `newton`, `singular-mass`, `explicit`, `non-finite`, `out-of-link`,
/// `singular-initial`, `step-limit`, `zeros`. A new error variant must get its own name here (no catch-all).
pub fn inverse_stop_kind(e: &crate::inverse::InverseError) -> &'static str {
    use crate::inverse::InverseError as E;
    match e {
        E::Ik(_) => "ik",
        E::Forward(f) => forward_stop_kind(f),
        E::Diverged { .. } => "diverged",
        E::LostPath { .. } => "lost-path",
        E::Zeros(_) => "zeros",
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
        E::StepLimit { .. } => "step-limit",
    }
}

/// The scene with link 2 divided into `elements` elements instead (the rest unchanged).
pub fn with_elements(scene: &Scene, elements: usize) -> Scene {
    let mut s = scene.clone();
    s.robot.link2.elements = elements;
    s
}
