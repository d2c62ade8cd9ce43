//! The generalized-α method (Chung & Hulbert 1993; Arnold & Brüls 2007) for
//! r(Q, Q̇, Q̈) = 0 (paper eq. 2).
//!
//! With h the step and the acceleration-like variable a,
//!
//! (1 − α_m)·a_{n+1} + α_m·a_n = (1 − α_f)·Q̈_{n+1} + α_f·Q̈_n,
//! Q_{n+1} = Q_n + h·Q̇_n + h²(½ − β)·a_n + h²β·a_{n+1},
//! Q̇_{n+1} = Q̇_n + h(1 − γ)·a_n + hγ·a_{n+1},
//! r(Q_{n+1}, Q̇_{n+1}, Q̈_{n+1}) = 0 on the free rows,
//!
//! α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1), γ = ½ − α_m + α_f, β = ¼(1 − α_m + α_f)²:
//! second order, unconditionally stable, high-frequency damping set by ρ∞ (1: none).
//!
//! Newton on Q̈_{n+1} ([`super::newton`]): the iteration matrix
//! S = ∂r/∂Q̈ + γ′·∂r/∂Q̇ + β′·∂r/∂Q with β′ = h²β(1−α_f)/(1−α_m), γ′ = hγ(1−α_f)/(1−α_m) is
//! formed by num-dual ([`Model::residual_jacobian`]: element by element from the one-pass
//! tangent of [`crate::dynamics::tangent`], or one dual residual per column for the dense M of
//! geometric stiffening), factored ([`super::arrowhead`]: a bordered banded LU in O(n), dense LU
//! for the dense M of geometric stiffening), and reused across steps (modified Newton) while it
//! converges well; it is re-formed when the step size or the free set changes, when an
//! iteration contracts by less than half, or once when a step reaches [`SLOW_ITERATIONS`]
//! iterations. Once a step's correction is below [`BROYDEN_START`] of the robot's size, its
//! further corrections are Broyden's (a secant method on top of the cached matrix, see
//! `broyden::Secant`): superlinear where modified Newton is linear, for a few vector
//! operations per iteration; the cached matrix itself is never changed.
//!
//! Predictor (`predictor.rs`): a step over an interval this stepper has solved before (the
//! inverse solvers' repeated trials from one accepted state) starts from that solution —
//! interpolated linearly in the joint force between the two such solutions nearest in force —
//! and with the Newton matrix that step ended with; else linear extrapolation of Q̈ from the
//! last two steps of a continuing run; else Q̈_n. The predictor is only the starting guess.
//!
//! Convergence test, under step control ([`super::control`], set by
//! [`Stepper::set_newton_tolerance`]): on every free coordinate i, the displacement correction
//! β′|ΔQ̈_i| ≤ tol_q,i and the velocity correction γ′|ΔQ̈_i| ≤ tol_v,i, the per-coordinate
//! tolerances a fixed fraction of the step's error tolerance
//! ([`super::control::Controller::newton_tolerance`]), or a correction within 64 ulps of the
//! largest free acceleration (the residual's rounding), or an iteration that has stopped
//! contracting after [`SLOW_ITERATIONS`] within the fixed-step test below. At fixed steps
//! (`solver.substeps`): the scaled displacement correction β′·max_k|ΔQ̈_k| ≤ tol·max(1, L1 + L2)
//! \[m or rad\] with tol = [`NEWTON_TOLERANCE`]·(h/1 ms)³, clamped to
//! \[[`NEWTON_FLOOR`], [`NEWTON_TOLERANCE`]\] (kept so that fixed-step results, and the
//! inverse solvers' outputs replayed at their substeps, stay as they were). The joint rows of
//! the residual at the returned state ([`Stepper::joint_rows`], the forces a prescribed motion
//! needs) come from the last evaluation plus the first-order change S·Δ of the final,
//! sub-tolerance correction. The residual max_i|r_i| on the free rows at the last iterate is
//! reported ([`GeneralizedAlpha::newton_report`], [`StepError::Newton`]), not tested: a test on
//! it as well would stop some steps at other iterates and change their results.

use super::control::NewtonTolerance;
use super::error::{StepError, check_finite};
use super::newton::{Convergence, Newton, Report, System};
use super::predictor::{Interval, Predictor};
use super::state::State;
use super::stepper::{Counters, StepContext, Stepper};
use crate::model::Model;

pub use super::newton::{
    BROYDEN_START, MAX_ITERATIONS, NEWTON_FLOOR, NEWTON_REFERENCE_STEP, NEWTON_TOLERANCE,
    SLOW_ITERATIONS,
};

/// The method's coefficients α_m, α_f, γ, β \[1\] (module docs).
#[derive(Clone, Copy, Debug)]
struct Coefficients {
    am: f64,
    af: f64,
    gamma: f64,
    beta: f64,
}

impl Coefficients {
    /// (β′, γ′) = (h²β, hγ)·(1 − α_f)/(1 − α_m) \[s², s\]: ∂Q_{n+1}/∂Q̈_{n+1} and
    /// ∂Q̇_{n+1}/∂Q̈_{n+1}.
    fn weights(&self, h: f64) -> (f64, f64) {
        let bp = h * h * self.beta * (1.0 - self.af) / (1.0 - self.am);
        let gp = h * self.gamma * (1.0 - self.af) / (1.0 - self.am);
        (bp, gp)
    }

    /// Q, Q̇ at t_{n+1} of the free coordinates from a trial Q̈_{n+1}.
    fn update(&self, s: &State, h: f64, acc1: &[f64], free: &[usize], out: &mut State) {
        for &i in free {
            let a1 = ((1.0 - self.af) * acc1[i] + self.af * s.acc[i] - self.am * s.a[i])
                / (1.0 - self.am);
            out.a[i] = a1;
            out.acc[i] = acc1[i];
            out.q[i] = s.q[i] + h * s.v[i] + h * h * ((0.5 - self.beta) * s.a[i] + self.beta * a1);
            out.v[i] = s.v[i] + h * ((1.0 - self.gamma) * s.a[i] + self.gamma * a1);
        }
    }
}

/// The generalized-α stepper with its cached Newton matrix.
pub struct GeneralizedAlpha {
    coefficients: Coefficients,
    /// Newton's method with its cached matrix and work counters.
    newton: Newton,
    /// The warm starts.
    predictor: Predictor,
    /// Rows 0 and 1 of r + F at the state last returned.
    joint_rows: Option<[f64; 2]>,
    /// Newton's per-coordinate tolerances under step control; `None`: the fixed-step test.
    tolerance: Option<NewtonTolerance>,
    /// What the last successful step's Newton iteration reported.
    report: Option<Report>,
    /// Steps taken.
    steps: usize,
}

impl GeneralizedAlpha {
    /// The method with spectral radius `rho_inf` ∈ \[0, 1\].
    pub fn new(rho_inf: f64) -> GeneralizedAlpha {
        let r = rho_inf.clamp(0.0, 1.0);
        let am = (2.0 * r - 1.0) / (r + 1.0);
        let af = r / (r + 1.0);
        let gamma = 0.5 - am + af;
        let beta = 0.25 * (1.0 - am + af).powi(2);
        GeneralizedAlpha {
            coefficients: Coefficients {
                am,
                af,
                gamma,
                beta,
            },
            newton: Newton::default(),
            predictor: Predictor::default(),
            joint_rows: None,
            tolerance: None,
            report: None,
            steps: 0,
        }
    }

    /// The last successful step's Newton iterations, last correction and residual.
    pub fn newton_report(&self) -> Option<Report> {
        self.report
    }
}

impl Stepper for GeneralizedAlpha {
    fn step(
        &mut self,
        model: &Model,
        s: &State,
        h: f64,
        ctx: &StepContext,
    ) -> Result<State, StepError> {
        let t1 = s.t + h;
        let f = (ctx.force)(t1);
        let c = self.coefficients;
        let weights = c.weights(h);
        let scale = (model.geometry.l1 + model.geometry.l2).max(1.0);
        let mut out = s.clone();
        out.t = t1;
        out.apply_fixed(&(ctx.fixed)(t1));
        let at = Interval {
            s,
            h,
            f,
            n: model.dofs(),
        };
        let mut acc1 = self.predictor.buffer();
        acc1.clone_from(&out.acc);
        let interval_matrix = self.predictor.predict(&at, ctx.free, &mut acc1);
        if let Some(m) = &interval_matrix {
            self.newton.jacobian.cache = Some(m.clone());
        }
        self.joint_rows = None;
        let update = |acc: &[f64], out: &mut State| c.update(s, h, acc, ctx.free, out);
        let system = System {
            model,
            free: ctx.free,
            f,
            t: t1,
            h,
            weights,
            scale,
            update: &update,
        };
        let test = Convergence::new(h, scale, weights, self.tolerance.as_ref());
        let solution = self.newton.solve(&system, &test, &mut acc1, &mut out)?;
        self.joint_rows = Some(solution.joint_rows);
        self.report = Some(solution.report);
        self.steps += 1;
        let matrix = if solution.refreshed {
            self.newton.jacobian.cache.clone()
        } else {
            interval_matrix
        };
        self.predictor.record(&at, ctx.free, &out, acc1, matrix);
        check_finite(&out)?;
        Ok(out)
    }

    fn reset(&mut self) {
        self.newton.jacobian.cache = None;
        self.predictor.reset();
    }

    fn joint_rows(&self) -> Option<[f64; 2]> {
        self.joint_rows
    }

    /// β − γ/2 + 1/12 ([`super::control`]): 0.0840 at ρ∞ = 0.9.
    fn error_coefficient(&self) -> Option<f64> {
        let c = &self.coefficients;
        Some(c.beta - 0.5 * c.gamma + 1.0 / 12.0)
    }

    fn set_newton_tolerance(&mut self, tolerance: Option<NewtonTolerance>) {
        self.tolerance = tolerance;
    }

    fn counters(&self) -> Counters {
        Counters {
            steps: self.steps,
            iterations: self.newton.iterations,
            jacobians: self.newton.jacobians,
        }
    }

    fn name(&self) -> &'static str {
        "generalized-alpha"
    }
}

/// Read-only access for the linearized step map of the whole-horizon inverse
/// (`crate::inverse::horizon`).
impl GeneralizedAlpha {
    /// The method's coefficients (α_m, α_f, γ, β) of the update formulas above \[1\].
    pub fn coefficients(&self) -> [f64; 4] {
        let c = &self.coefficients;
        [c.am, c.af, c.gamma, c.beta]
    }
}
