//! The paper's bisection algorithm (My & Bien 2020, §"Inverse dynamics analysis"; SPEC §2).
//!
//! On the grid t_i = i·T/m, the joint forces are held constant over (t_{i−1}, t_i]. At t_i:
//!
//! 1. F^r(t_i): the rigid inverse dynamics at χ(t_i) ([`crate::rigid`]).
//! 2. One forward integration of the flexible model from the accepted state at t_{i−1} under
//!    F^r gives the tip χ^C(t_i).
//! 3. δ = |Δχ × χ̇(t_i)| / |χ̇(t_i)|, Δχ = χ(t_i) − χ^C(t_i) (eq. 21); δ = |Δχ| where χ̇ = 0.
//! 4. F^U = F^r + κ·ΔF from the rigid model's response to Δχ ([`Step4`]).
//! 5. Loop: F_M = ½(F^U + F^r); integrate under F_M; δ_f := previous δ; recompute δ; if
//!    δ_f < δ then F^U := F_M else F^r := F_M; until δ < ε or the iteration cap.
//! 6. F(t_i) = F_M (the last midpoint), accepted as it is; a step that hits the cap is counted
//!    as failed, never hidden.
//!
//! If δ(F^r) < ε already at step 3, F^r is accepted without a bisection.
//!
//! # The reading of step 4
//! The paper: "corresponding to Δχ, compute ΔΘ and its time derivatives via the inverse
//! kinematics of the rigid model; substituting them into eq. 2 (neglecting the elastic
//! deformation) yields ΔF". A force held over one step moves the joints from rest by
//! ½·Θ̈·Δt², so the joint correction ΔΘ needs ΔΘ̈ = 2ΔΘ/Δt² and reaches ΔΘ̇ = 2ΔΘ/Δt at the
//! step's end; ΔF = M_r·ΔΘ̈ + D_r·ΔΘ̇ (the velocity-product terms, quadratic in the small
//! ΔΘ̇, are neglected). The two readings of ΔΘ offered:
//! - [`Step4::RigidDelta`] (`"rigid-delta"`, default): ΔΘ = J(q^r)⁻¹·Δχ, the rigid tip
//!   Jacobian's linear response — the most literal "corresponding to Δχ";
//! - [`Step4::RigidIk`] (`"rigid-ik"`): ΔΘ = IK(χ(t_i)) − IK(χ^C(t_i)) by the closed-form IK
//!   (the same to first order; differs for large Δχ, and fails where χ^C leaves the workspace).

use super::error::InverseError;
use super::outcome::{InverseOutcome, InverseRow};
use crate::integrate::{Method, State, Stepper};
use crate::model::Model;
use crate::rigid::{RigidRow, inverse_kinematics, rigid_trajectory};
use crate::robot::Branch;
use crate::simulate::{JointDrive, Simulation, forces::ForceInput};
use crate::time_grid::TimeGrid;
use crate::trajectory::Trajectory;
use crate::validate::{Invalid, require};
use nalgebra::{Matrix2, Vector2};

/// The reading of the paper's step 4 (`solver.step4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Step4 {
    /// ΔΘ = J⁻¹Δχ.
    RigidDelta,
    /// ΔΘ = IK(χ) − IK(χ^C).
    RigidIk,
}

impl Step4 {
    /// Every reading with its name in `solver.step4`.
    pub const NAMED: &'static [(&'static str, Step4)] = &[
        ("rigid-delta", Step4::RigidDelta),
        ("rigid-ik", Step4::RigidIk),
    ];
}

/// `solver.epsilon`, `kappa`, `max_iterations`, `step4`: the paper's algorithm's settings as a
/// scene gives them (SPEC §2), each with its default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Params {
    /// ε: tolerance on the tip error δ \[m\], > 0; default 1e-6
    pub epsilon: f64,
    /// κ: gain of the force update F^U = F^r + κ·ΔF \[1\], > 0; default 3
    pub kappa: f64,
    /// Cap on the bisection iterations per step, 1 ≤ cap ≤ 10⁵; default 60
    pub max_iterations: usize,
    /// The reading of the paper's step 4; default `"rigid-delta"`
    pub step4: Step4,
}

impl Params {
    /// Default ε \[m\]: 1e-6, the paper's.
    pub const DEFAULT_EPSILON: f64 = 1e-6;
    /// Default κ: 3, the paper's.
    pub const DEFAULT_KAPPA: f64 = 3.0;
    /// Default iteration cap per step.
    pub const DEFAULT_MAX_ITERATIONS: usize = 60;

    /// Checks every field against the range its key allows.
    ///
    /// # Errors
    /// [`Invalid`] naming the first key out of range.
    pub fn validate(&self) -> Result<(), Invalid> {
        let finite_positive = |x: f64| x > 0.0 && x.is_finite();
        require(finite_positive(self.epsilon), "solver.epsilon", "> 0")?;
        require(finite_positive(self.kappa), "solver.kappa", "> 0")?;
        require(
            (1..=MAX_ITERATIONS).contains(&self.max_iterations),
            "solver.max_iterations",
            "an integer in [1, 100000]",
        )
    }
}

impl Default for Params {
    fn default() -> Params {
        Params {
            epsilon: Params::DEFAULT_EPSILON,
            kappa: Params::DEFAULT_KAPPA,
            max_iterations: Params::DEFAULT_MAX_ITERATIONS,
            step4: Step4::RigidDelta,
        }
    }
}

/// The largest iteration cap a scene may set.
pub const MAX_ITERATIONS: usize = 100_000;

/// Settings of the algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// T \[s\].
    pub duration: f64,
    /// m.
    pub steps: usize,
    /// ε \[m\].
    pub epsilon: f64,
    /// κ.
    pub kappa: f64,
    /// Bisection cap per step.
    pub max_iterations: usize,
    /// Reading of step 4.
    pub step4: Step4,
    /// IK branch.
    pub branch: Branch,
    /// Integrator substeps per grid step (fixed steps; unused under `control`).
    pub substeps: usize,
    /// Steps chosen by accuracy inside each trial at this setting (`solver.rtol`), for a method
    /// that estimates its error; `None`: `substeps` fixed steps.
    pub control: Option<crate::integrate::control::Control>,
}

impl Settings {
    /// The algorithm's settings on `grid` for IK branch `branch` and the scene's `params`, at
    /// `substeps` fixed integrator steps per grid step or the step control `control`.
    pub fn new(
        grid: TimeGrid,
        branch: Branch,
        params: &Params,
        substeps: usize,
        control: Option<crate::integrate::control::Control>,
    ) -> Settings {
        Settings {
            duration: grid.duration,
            steps: grid.steps,
            epsilon: params.epsilon,
            kappa: params.kappa,
            max_iterations: params.max_iterations,
            step4: params.step4,
            branch,
            substeps,
            control,
        }
    }
}

/// δ of eq. 21.
pub fn delta(dchi: [f64; 2], chid: [f64; 2]) -> f64 {
    let speed = chid[0].hypot(chid[1]);
    if speed == 0.0 {
        dchi[0].hypot(dchi[1])
    } else {
        (dchi[0] * chid[1] - dchi[1] * chid[0]).abs() / speed
    }
}

/// Runs the paper's algorithm on `model` along `trajectory` with the integrator `method`.
/// `progress(i)` after each step.
///
/// The bisection's trials run on one stepper (its Newton matrices and warm starts shared
/// across the trials of a step); the accepted force of each step is then integrated once more
/// on a second stepper that sees only the accepted steps, as a replay through `simulate` does.
/// The row reports that state, so the written forces replay to the last bit. Where a step's
/// implicit equations have more than one root (a wild trial force on a coarse substep) the two
/// may differ: the step's δ is that of the replayed state, and a step whose replayed δ is not
/// below ε is counted as failed.
pub fn solve(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    method: Method,
    progress: &mut dyn FnMut(usize),
) -> InverseOutcome {
    let mut trials = method.stepper();
    let mut accepted = method.stepper();
    let mut out = InverseOutcome::empty();
    let ctx = Context {
        model,
        rigid: model.rigid(),
        trajectory,
        settings: &settings,
    };
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(model, &drive);
    sim.set_control(
        settings.control,
        accepted.as_ref(),
        crate::time_grid::TimeGrid::new(settings.duration, settings.steps).dt(),
    );
    let (rows, mut s) = match start(&ctx, &mut sim) {
        Ok(b) => b,
        Err(e) => {
            out.failure = Some(e);
            return out;
        }
    };
    out.rows
        .push(row(model, &s, &rows[0], rows[0].f, trajectory, 0, 0));
    out.note_rate(model, &s);
    for i in 1..=settings.steps {
        let steppers: [&mut dyn Stepper; 2] = [trials.as_mut(), accepted.as_mut()];
        let next = advance(
            &ctx,
            &mut sim,
            steppers,
            &s,
            [&rows[i - 1], &rows[i]],
            &mut out,
        );
        match next {
            Ok(n) => s = n,
            Err(e) => {
                out.failure = Some(e);
                return out;
            }
        }
        progress(i);
    }
    out.warnings = sim.control_warnings();
    out
}

/// What every step of a run shares: the flexible model, its rigid counterpart, the path and
/// the settings.
struct Context<'a> {
    model: &'a Model,
    rigid: Model,
    trajectory: &'a Trajectory,
    settings: &'a Settings,
}

/// The rigid motion at the grid points (the error if the path leaves the workspace) and the
/// fixed start at t = 0 (SPEC §1): the rigid IK of χ(0), χ̇(0), elastic coordinates at rest
/// at zero, its accelerations consistent under the rigid force F^r(0).
fn start(ctx: &Context, sim: &mut Simulation) -> Result<(Vec<RigidRow>, State), InverseError> {
    let settings = ctx.settings;
    let rows = rigid_trajectory(
        &ctx.rigid,
        ctx.trajectory,
        settings.branch,
        settings.duration,
        settings.steps,
    )?;
    let r0 = &rows[0];
    let mut s = State::zeros(ctx.model.dofs());
    s.q[..2].copy_from_slice(&r0.state.q);
    s.v[..2].copy_from_slice(&r0.state.qd);
    sim.start(&mut s, r0.f)?;
    Ok((rows, s))
}

/// One step of the run from the accepted state `s` at t_{i−1} to t_i (`rows`: the rigid
/// rows at both): steps 1–6 on the trial stepper, then the force found replayed on the
/// accepted one (`steppers`: trial, accepted) and its row written; the state reached, or why
/// the run stops there.
fn advance(
    ctx: &Context,
    sim: &mut Simulation,
    steppers: [&mut dyn Stepper; 2],
    s: &State,
    rows: [&RigidRow; 2],
    out: &mut InverseOutcome,
) -> Result<State, InverseError> {
    let [trials, accepted] = steppers;
    let [prev, r] = rows;
    match step(ctx, sim, trials, s, r, prev) {
        Ok((_, f, iterations, integrations, _)) => {
            out.forward_integrations += integrations + 1;
            accept(
                ctx,
                sim,
                accepted,
                s,
                r,
                (f, iterations, integrations + 1),
                out,
            )
        }
        Err((e, integrations)) => {
            out.forward_integrations += integrations;
            Err(e)
        }
    }
}

/// Integrates the step's accepted force from `s` to t_i = `r.t` on the replay `stepper`,
/// commits it and writes its row (`found`: the force, the bisection iterations and the
/// integrations of the step), counting the step as failed if its replayed δ ≥ ε; the state
/// reached, or why the run stops there.
fn accept(
    ctx: &Context,
    sim: &mut Simulation,
    stepper: &mut dyn Stepper,
    s: &State,
    r: &RigidRow,
    found: ([f64; 2], usize, usize),
    out: &mut InverseOutcome,
) -> Result<State, InverseError> {
    let (model, settings) = (ctx.model, ctx.settings);
    let (f, iterations, integrations) = found;
    let trial = sim.trial(stepper, s, r.t, settings.substeps, f)?;
    sim.commit(&trial);
    let s = trial.state;
    out.note_rate(model, &s);
    out.rows.push(row(
        model,
        &s,
        r,
        f,
        ctx.trajectory,
        iterations,
        integrations,
    ));
    if out.rows.last().is_some_and(|r| r.delta >= settings.epsilon) {
        out.failed_steps += 1;
    }
    within_bounds(model, &s, out.rows.last().map_or(0.0, |r| r.tip_error))?;
    Ok(s)
}

/// The run's bounds at an accepted state `s` with tip error `err` \[m\]: the error if a nodal
/// deflection exceeds L2 (diverged) or the tip is farther than the reach L1 + L2 from the path.
fn within_bounds(model: &Model, s: &State, err: f64) -> Result<(), InverseError> {
    let n = model.dofs();
    let wmax = (2..n).step_by(2).map(|k| s.q[k].abs()).fold(0.0, f64::max);
    if !wmax.is_finite() || wmax > model.geometry.l2 {
        return Err(InverseError::Diverged {
            t: s.t,
            w: wmax,
            l2: model.geometry.l2,
        });
    }
    let reach = model.geometry.l1 + model.geometry.l2;
    if !err.is_finite() || err > reach {
        return Err(InverseError::LostPath {
            t: s.t,
            error: err,
            reach,
        });
    }
    Ok(())
}

type StepResult =
    Result<(crate::simulate::Trial, [f64; 2], usize, usize, bool), (InverseError, usize)>;

/// Steps 1–6 at t_i = `r.t` from the accepted state `s` (`prev` the rigid row at t_{i−1}):
/// the trial reached, the force found, the bisection iterations, the integrations, and
/// whether the cap was hit; or the error and the integrations spent.
fn step(
    ctx: &Context,
    sim: &mut Simulation,
    stepper: &mut dyn Stepper,
    s: &State,
    r: &RigidRow,
    prev: &RigidRow,
) -> StepResult {
    let (model, settings) = (ctx.model, ctx.settings);
    let t = r.t;
    let (chi, chid, _) = ctx.trajectory.derivatives(t);
    let mut integrations = 0;
    let mut integrate = |f: [f64; 2], integrations: &mut usize| {
        *integrations += 1;
        sim.trial(stepper, s, t, settings.substeps, f)
    };
    let eval = |trial: &crate::simulate::Trial| {
        let tip = model.tip(&trial.state.q);
        let d = [chi[0] - tip[0], chi[1] - tip[1]];
        (delta(d, chid), d, tip)
    };
    // Steps 1–3.
    let mut fr = r.f;
    let first = integrate(fr, &mut integrations).map_err(|e| (e.into(), integrations))?;
    let (mut d_prev, dchi, tip) = eval(&first);
    if d_prev < settings.epsilon {
        return Ok((first, fr, 0, integrations, false));
    }
    // Step 4.
    let mut fu = upper_force(ctx, r, t - prev.t, [chi, tip, dchi]);
    // Step 5: the paper's loop.
    let (mut last, mut last_f) = (first, fr);
    let mut fm;
    let mut iterations = 0;
    while iterations < settings.max_iterations {
        iterations += 1;
        fm = [0.5 * (fu[0] + fr[0]), 0.5 * (fu[1] + fr[1])];
        // A candidate the forward model cannot integrate counts as δ = ∞ (the bracket then
        // shrinks towards F^r); the step keeps the last integrable state.
        let (dm_, trial) = match integrate(fm, &mut integrations) {
            Ok(trial) => (eval(&trial).0, Some(trial)),
            Err(_) => (f64::INFINITY, None),
        };
        let d_f = d_prev;
        d_prev = dm_;
        if let Some(trial) = trial {
            last = trial;
            last_f = fm;
        }
        if d_prev < settings.epsilon {
            return Ok((last, last_f, iterations, integrations, false));
        }
        if d_f < d_prev {
            fu = fm;
        } else {
            fr = fm;
        }
    }
    Ok((last, last_f, iterations, integrations, true))
}

/// Step 4: F^U = F^r + κ·ΔF, ΔF = M_r·ΔΘ̈ + D_r·ΔΘ̇ with ΔΘ̈ = 2ΔΘ/Δt², ΔΘ̇ = 2ΔΘ/Δt over the
/// step `dt` \[s\] (module docs), ΔΘ from `tips` = (χ(t_i), χ^C(t_i), Δχ) by the reading of
/// step 4 (zero where it cannot be formed).
fn upper_force(ctx: &Context, r: &RigidRow, dt: f64, tips: [[f64; 2]; 3]) -> [f64; 2] {
    let (rigid, settings) = (&ctx.rigid, ctx.settings);
    let [chi, tip, dchi] = tips;
    let t = r.t;
    let dtheta = match settings.step4 {
        Step4::RigidDelta => {
            let j = jacobian(rigid, r.state.q);
            j.try_inverse().map(|ji| ji * Vector2::from(dchi))
        }
        Step4::RigidIk => {
            let a = inverse_kinematics(&rigid.geometry, settings.branch, t, chi);
            let b = inverse_kinematics(&rigid.geometry, settings.branch, t, tip);
            match (a, b) {
                (Ok(a), Ok(b)) => Some(Vector2::new(a[0] - b[0], a[1] - b[1])),
                _ => None,
            }
        }
    }
    .unwrap_or_else(Vector2::zeros);
    let e = rigid.evaluate(&r.state.q, &r.state.qd);
    let m = Matrix2::new(
        e.mass[(0, 0)],
        e.mass[(0, 1)],
        e.mass[(1, 0)],
        e.mass[(1, 1)],
    );
    let dm = rigid.damping_matrix(&e.mass, &[0.0; 2]);
    let d = Matrix2::new(dm[(0, 0)], dm[(0, 1)], dm[(1, 0)], dm[(1, 1)]);
    let df = m * (dtheta * (2.0 / (dt * dt))) + d * (dtheta * (2.0 / dt));
    [
        r.f[0] + settings.kappa * df[0],
        r.f[1] + settings.kappa * df[1],
    ]
}

/// The rigid tip Jacobian ∂χ/∂q at q (num-dual).
fn jacobian(rigid: &Model, q: [f64; 2]) -> Matrix2<f64> {
    use crate::ad::{partial, seed};
    let tip = rigid
        .geometry
        .rigid_tip(seed::<2, _>(q[0], 0), seed::<2, _>(q[1], 1));
    Matrix2::new(
        partial(&tip[0], 0),
        partial(&tip[0], 1),
        partial(&tip[1], 0),
        partial(&tip[1], 1),
    )
}

/// The output row at t_i = `r.t` of the state `s` reached under the held force `f` (shared
/// with the whole-horizon solver).
pub(crate) fn row(
    model: &Model,
    s: &State,
    r: &RigidRow,
    f: [f64; 2],
    trajectory: &Trajectory,
    iterations: usize,
    integrations: usize,
) -> InverseRow {
    let (chi, chid, _) = trajectory.derivatives(r.t);
    let tip = model.tip(&s.q);
    let d = [chi[0] - tip[0], chi[1] - tip[1]];
    let (w, sl) = model.tip_deflection(&s.q);
    InverseRow {
        t: r.t,
        q: [s.q[0], s.q[1]],
        q_rigid: r.state.q,
        f,
        f_rigid: r.f,
        tip,
        w_tip: w,
        slope_tip: sl,
        delta: delta(d, chid),
        tip_error: d[0].hypot(d[1]),
        iterations,
        integrations,
    }
}
