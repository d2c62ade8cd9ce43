//! Time integration of the equations of motion (paper eq. 2) over one step.
//!
//! Two seams implement [`Stepper`]:
//! - [`generalized_alpha`]: the implicit generalized-α method of Chung & Hulbert (1993) in the
//!   form of Arnold & Brüls (2007) (equilibrium at t_{n+1}), second order, with user-set
//!   spectral radius ρ∞ — the method for the stiff elastic coordinates;
//! - [`explicit`]: an explicit adaptive Dormand–Prince 5(4) (`ode_solvers::Dopri5`), a
//!   high-accuracy reference for non-stiff cross-checks.
//!
//! [`control`] chooses generalized-α's steps by its local error estimate (`solver.rtol`);
//! [`arrowhead`] factors and solves generalized-α's Newton matrix.
//!
//! A step knows which coordinates are unknown ([`StepContext::free`]); every other coordinate
//! is given by [`StepContext::fixed`] (clamped elastic coordinates at zero, or joints with a
//! prescribed motion).

pub mod arrowhead;
pub mod control;
pub mod explicit;
pub mod generalized_alpha;
pub mod settings;

use crate::model::Model;

/// The state at one time: Q, Q̇, Q̈ and the generalized-α acceleration-like variable a.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// t \[s\].
    pub t: f64,
    /// Q.
    pub q: Vec<f64>,
    /// Q̇.
    pub v: Vec<f64>,
    /// Q̈.
    pub acc: Vec<f64>,
    /// a (generalized-α history; equal to Q̈ after a restart).
    pub a: Vec<f64>,
}

impl State {
    /// The state at rest at zero, t = 0, for `n` coordinates.
    pub fn zeros(n: usize) -> State {
        State {
            t: 0.0,
            q: vec![0.0; n],
            v: vec![0.0; n],
            acc: vec![0.0; n],
            a: vec![0.0; n],
        }
    }

    /// Sets the non-free coordinates from `fixed` values (index, q, q̇, q̈); their a = q̈.
    pub fn apply_fixed(&mut self, fixed: &[(usize, f64, f64, f64)]) {
        for &(i, q, v, a) in fixed {
            self.q[i] = q;
            self.v[i] = v;
            self.acc[i] = a;
            self.a[i] = a;
        }
    }
}

/// Values of the non-free coordinates at time t: (index, q, q̇, q̈).
pub type Fixed<'a> = &'a dyn Fn(f64) -> Vec<(usize, f64, f64, f64)>;

/// What a step needs besides the state.
pub struct StepContext<'a> {
    /// The unknown coordinates (ascending 0-based indices into Q).
    pub free: &'a [usize],
    /// The prescribed ones at time t (clamped elastic coordinates: zeros).
    pub fixed: Fixed<'a>,
    /// Joint forces (f1, f2) at time t within the step \[N or N·m\].
    pub force: &'a dyn Fn(f64) -> [f64; 2],
}

/// Errors of a step, naming the time.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// Newton's method did not converge.
    #[error(
        "Newton did not converge at t = {t} s ({iterations} iterations, last correction {correction:.3e})", t = crate::expr::Short(*t)
    )]
    Newton {
        /// Time \[s\].
        t: f64,
        /// Iterations spent.
        iterations: usize,
        /// Size of the last displacement correction (scaled).
        correction: f64,
    },
    /// The mass matrix on the free coordinates is not positive definite.
    #[error("the mass matrix is singular at t = {t} s", t = crate::expr::Short(*t))]
    SingularMass {
        /// Time \[s\].
        t: f64,
    },
    /// The explicit integrator failed (step size underflow, too many steps).
    #[error("explicit integrator failed at t = {t} s: {reason}", t = crate::expr::Short(*t))]
    Explicit {
        /// Time \[s\].
        t: f64,
        /// Its message.
        reason: String,
    },
    /// The state became NaN or infinite.
    #[error("the state is not finite at t = {t} s (coordinate {index})", t = crate::expr::Short(*t))]
    NonFinite {
        /// Time \[s\].
        t: f64,
        /// 0-based coordinate.
        index: usize,
    },
}

/// Work counters of a stepper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Steps taken.
    pub steps: usize,
    /// Newton iterations (implicit) or right-hand-side evaluations (explicit).
    pub iterations: usize,
    /// Newton matrices formed (implicit) or rejected steps (explicit).
    pub jacobians: usize,
}

/// One integration step of `h` seconds from `s`.
pub trait Stepper {
    /// Integrates from `s` to `s.t + h`.
    fn step(
        &mut self,
        model: &Model,
        s: &State,
        h: f64,
        ctx: &StepContext,
    ) -> Result<State, StepError>;
    /// Forgets cached matrices (after a change of the free set).
    fn reset(&mut self);
    /// Rows 0 and 1 of M·Q̈ + C·Q̇ + D·Q̇ + K·Q − G at the state the last successful
    /// [`Stepper::step`] returned, if the stepper evaluated them there (the joint forces a
    /// prescribed motion needs); `None` otherwise.
    fn joint_rows(&self) -> Option<[f64; 2]> {
        None
    }
    /// The coefficient c of the local error estimate e ≈ c·h²·(a_{n+1} − a_n) of a step
    /// ([`control`]); `None` for a stepper that controls its own error inside a step.
    fn error_coefficient(&self) -> Option<f64> {
        None
    }
    /// Sets the per-coordinate tolerances of the stepper's Newton iteration for the following
    /// steps ([`control::NewtonTolerance`]); `None`: its fixed-step test.
    fn set_newton_tolerance(&mut self, _tolerance: Option<control::NewtonTolerance>) {}
    /// Work done so far.
    fn counters(&self) -> Counters;
    /// A short name for reports.
    fn name(&self) -> &'static str;
}

/// Which stepper a scene asks for (`solver.integrator`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Generalized-α with spectral radius ρ∞ at infinite frequency.
    GeneralizedAlpha {
        /// ρ∞ in \[0, 1\].
        rho_inf: f64,
    },
    /// An explicit Dormand–Prince pair with relative and absolute tolerances.
    Explicit {
        /// Which pair.
        pair: explicit::Pair,
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Method {
    /// The method a scene's `[solver]` names (default generalized-α with its ρ∞).
    pub fn from_settings(s: &settings::Integration) -> Method {
        match s.method {
            settings::Integrator::Dopri5 => Method::Explicit {
                pair: explicit::Pair::Dopri5,
                rtol: s.explicit_rtol(),
                atol: s.atol,
            },
            settings::Integrator::GeneralizedAlpha => {
                Method::GeneralizedAlpha { rho_inf: s.rho_inf }
            }
        }
    }

    /// A boxed stepper of this method.
    pub fn stepper(self) -> Box<dyn Stepper> {
        match self {
            Method::GeneralizedAlpha { rho_inf } => {
                Box::new(generalized_alpha::GeneralizedAlpha::new(rho_inf))
            }
            Method::Explicit { pair, rtol, atol } => {
                Box::new(explicit::Explicit::new(pair, rtol, atol))
            }
        }
    }
}

/// Checks that every entry of a state is finite.
pub(crate) fn check_finite(s: &State) -> Result<(), StepError> {
    for (i, x) in s.q.iter().chain(&s.v).enumerate() {
        if !x.is_finite() {
            return Err(StepError::NonFinite {
                t: s.t,
                index: i % s.q.len(),
            });
        }
    }
    Ok(())
}

/// Largest h·ω_max that the automatic substep rule allows: 2.
///
/// A joint force applied to the clamped root of a very flexible link 2 excites the highest
/// free mode (the root section turning against the lagging beam) with a large amplitude. At
/// h·ω_max ≫ 1 generalized-α does not resolve it, and the unresolved whip of the root angle
/// couples through the centrifugal terms into the linear beam's divergence above its first
/// frequency: on the paper's C_PR scene (ω_max ≈ 400 rad/s) the grid step 10 ms blows up
/// within 0.1 s, while 5 ms substeps run the whole 4 s and agree with 1 ms substeps.
pub const MAX_H_OMEGA: f64 = 2.0;
/// Cap of the fixed automatic rule ([`auto_substeps`]: the base of the stable and horizon
/// inverses' substeps, the sweep's and the golden forward runs): a stiff beam (ω_max ~ 1e7
/// rad/s) whose motion is smooth keeps a step of at most 1/8 of the grid step rather than
/// thousands of substeps. Where the cap leaves h·ω_max above [`MAX_H_OMEGA`], the stable and
/// horizon inverses warn (`run::command`); `simulate` and the paper's algorithm choose their
/// steps by accuracy instead ([`control`]).
pub const MAX_AUTO_SUBSTEPS: usize = 8;

/// The highest frequency ω_max \[rad/s\] of the linearized free system (joints free, u = 0)
/// at joint coordinates `q`: the largest root of det(K − ω²M) = 0 on the active coordinates.
/// 0 where the active set or the mass matrix's factor cannot be formed (then no mode is
/// known to be unresolved).
pub fn highest_frequency(model: &Model, q: [f64; 2]) -> f64 {
    let n = model.dofs();
    let mut full = vec![0.0; n];
    full[..2].copy_from_slice(&q);
    let Ok(active) = model.active(q[1]) else {
        return 0.0;
    };
    let m = model.mass_matrix(&full);
    let pick = |a: &nalgebra::DMatrix<f64>| {
        nalgebra::DMatrix::from_fn(active.len(), active.len(), |r, c| a[(active[r], active[c])])
    };
    let Some(chol) = pick(&m).cholesky() else {
        return 0.0;
    };
    let Some(li) = chol.l().try_inverse() else {
        return 0.0;
    };
    let a = &li * pick(&model.stiffness_at(q[1])) * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    a.symmetric_eigen().eigenvalues.max().max(0.0).sqrt()
}

/// Substeps per grid step Δt when the scene does not set them: the least k with
/// (Δt/k)·ω_max ≤ [`MAX_H_OMEGA`], at most [`MAX_AUTO_SUBSTEPS`]; 1 for the explicit method.
pub fn auto_substeps(model: &Model, q: [f64; 2], dt: f64) -> usize {
    let w = highest_frequency(model, q);
    ((dt * w / MAX_H_OMEGA).ceil() as usize).clamp(1, MAX_AUTO_SUBSTEPS)
}
