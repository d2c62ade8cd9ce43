//! Newton's method on the implicit equations of one step, r(Q_{n+1}, Q̇_{n+1}, Q̈_{n+1}) = 0 on
//! the free rows, solved for Q̈_{n+1} with Q_{n+1}, Q̇_{n+1} affine in it ([`System::update`]).
//!
//! Its parts, kept apart:
//! - the convergence test ([`Convergence`]): on the displacement and velocity corrections
//!   β′|ΔQ̈_i|, γ′|ΔQ̈_i| (the iteration also reports the residual, [`Report::residual`], without
//!   testing it: a test on the residual as well would stop some steps at other iterates and
//!   change their results);
//! - the Newton matrix S = ∂r/∂Q̈ + γ′·∂r/∂Q̇ + β′·∂r/∂Q and the policy that re-forms it
//!   ([`Jacobian`], `Refresh`): reused across iterations and steps (modified Newton) while it
//!   converges well, re-formed when the step size or the free set changes, when an iteration
//!   contracts by less than [`POOR_CONTRACTION`], or once at [`SLOW_ITERATIONS`]; Broyden's
//!   updates (`broyden.rs`) once a correction is below [`BROYDEN_START`];
//! - the loop ([`Newton::solve`]).
//!
//! The generalized-α module docs ([`super::generalized_alpha`]) state the method and its
//! tolerances.

use super::arrowhead::NewtonFactor;
use super::broyden::Secant;
use super::error::StepError;
use super::state::State;
use crate::dynamics::JacobianWeights;
use crate::model::Model;
use crate::model::mass::Evaluation;
use nalgebra::{DMatrix, DVector};

/// Displacement-correction tolerance of Newton's method at the reference step
/// [`NEWTON_REFERENCE_STEP`], relative to the robot's size: 1e-10, i.e. 0.1 nm on a 1 m arm.
pub const NEWTON_TOLERANCE: f64 = 1e-10;
/// The step \[s\] at which [`NEWTON_TOLERANCE`] applies. The tolerance scales as (h/h_ref)³,
/// like the method's local error, so that the Newton error summed over a run
/// (≈ tol·T/h ∝ h²) stays below the O(h²) discretization error however far the step is
/// refined — down to the floor [`NEWTON_FLOOR`].
pub const NEWTON_REFERENCE_STEP: f64 = 1e-3;
/// The smallest tolerance used: 1e-14 of the robot's size, a few ulps of its coordinates.
pub const NEWTON_FLOOR: f64 = 1e-14;
/// Under step control, a correction of at most this fraction of the largest free acceleration
/// |Q̈_j| counts as converged whatever the tolerances: 64 ulps, the rounding with which the
/// residual (and so the correction) is evaluated.
const ROUNDING: f64 = 64.0 * f64::EPSILON;
/// Iteration cap per step (after one refresh of the Newton matrix).
pub const MAX_ITERATIONS: usize = 30;
/// An iteration whose correction shrinks by less than this factor (0.5: modified Newton no
/// longer gains a digit in ~3 iterations) triggers a fresh matrix.
pub const POOR_CONTRACTION: f64 = 0.5;
/// Reaching this many iterations in a step also triggers a fresh matrix (once): 10, since a
/// matrix costs about ten modified-Newton iterations.
pub const SLOW_ITERATIONS: usize = 10;
/// Broyden's updates start once the displacement correction is below this fraction of the
/// robot's size (1e-4: 0.1 mm on a 1 m arm), i.e. once the iterate is in the basin of the root
/// that modified Newton, with its refreshes, is heading for. Updating from the first iteration
/// converges faster still but, in steps too long for the motion (the extreme scenes at their
/// automatic substeps), reaches other roots of the implicit equations.
pub const BROYDEN_START: f64 = 1e-4;
/// Newton matrices formed at most per step.
const MAX_REFRESHES: usize = 8;

/// Per-coordinate absolute tolerances of Newton's stopping test: a correction ΔQ̈ converges
/// when β′|ΔQ̈_i| ≤ `q\[i\]` and γ′|ΔQ̈_i| ≤ `v\[i\]` on every free coordinate i.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonTolerance {
    /// Displacement tolerances \[m or rad\], dim Q.
    pub q: Vec<f64>,
    /// Velocity tolerances \[m/s or rad/s\], dim Q.
    pub v: Vec<f64>,
}

/// One step's system for Newton: what r and S are evaluated at, and how an iterate Q̈_{n+1}
/// makes Q_{n+1}, Q̇_{n+1}.
pub struct System<'a> {
    /// The model.
    pub model: &'a Model,
    /// The unknown coordinates (ascending indices into Q).
    pub free: &'a [usize],
    /// Joint forces (f1, f2) at t_{n+1} \[N or N·m\].
    pub f: [f64; 2],
    /// t_{n+1} \[s\] (for the errors).
    pub t: f64,
    /// The step h \[s\].
    pub h: f64,
    /// β′ = ∂Q_{n+1}/∂Q̈_{n+1} \[s²\] and γ′ = ∂Q̇_{n+1}/∂Q̈_{n+1} \[s\].
    pub weights: (f64, f64),
    /// The robot's size max(1, L1 + L2) \[m\], the scale of [`BROYDEN_START`].
    pub scale: f64,
    /// Writes Q, Q̇ (and a, Q̈) at t_{n+1} of the free coordinates from a trial Q̈_{n+1}.
    pub update: &'a dyn Fn(&[f64], &mut State),
}

/// Newton's convergence test on the corrections ΔQ̈ (module docs of
/// [`super::generalized_alpha`]).
pub struct Convergence<'a> {
    /// The fixed-step tolerance on β′·max_k|ΔQ̈_k| \[m or rad\].
    tol: f64,
    /// The per-coordinate tolerances under step control; `None`: the fixed-step test.
    control: Option<&'a NewtonTolerance>,
    /// β′ and γ′ \[s², s\].
    weights: (f64, f64),
}

impl<'a> Convergence<'a> {
    /// The test of a step of `h` \[s\] on a robot of size `scale` \[m\], with the weights
    /// (β′, γ′) and the step control's tolerances if any.
    pub fn new(
        h: f64,
        scale: f64,
        weights: (f64, f64),
        control: Option<&'a NewtonTolerance>,
    ) -> Convergence<'a> {
        let tol = (NEWTON_TOLERANCE * (h / NEWTON_REFERENCE_STEP).powi(3))
            .clamp(NEWTON_FLOOR, NEWTON_TOLERANCE)
            * scale;
        Convergence {
            tol,
            control,
            weights,
        }
    }

    /// Whether the correction `delta` (ordered as `free`) that made the iterate `acc1` is
    /// converged.
    fn converged(&self, delta: &DVector<f64>, acc1: &[f64], free: &[usize]) -> bool {
        let (bp, gp) = self.weights;
        match self.control {
            None => bp * delta.amax() <= self.tol,
            Some(t) => {
                // a correction at the rounding of the accelerations themselves is as
                // converged as the residual's evaluation allows (stiff beams, tiny steps)
                let noise = ROUNDING * free.iter().fold(0.0f64, |m, &i| m.max(acc1[i].abs()));
                free.iter().enumerate().all(|(r, &i)| {
                    let d = delta[r].abs();
                    d <= noise || (bp * d <= t.q[i] && gp * d <= t.v[i])
                })
            }
        }
    }

    /// Under control: an iteration that has stopped contracting after [`SLOW_ITERATIONS`]
    /// (correction `size` against the previous `last`), at a correction within the fixed-step
    /// test, is at the rounding floor of the residual (a stiff beam at a tiny step): more
    /// iterations cannot reduce it.
    fn stalled(&self, iterations: usize, size: f64, last: f64) -> bool {
        self.control.is_some()
            && iterations >= SLOW_ITERATIONS
            && size > POOR_CONTRACTION * last
            && size <= self.tol
    }
}

/// The Newton matrix S formed for a step size and free set, factored.
#[derive(Clone)]
pub struct NewtonMatrix {
    /// The step h \[s\] it was formed for.
    h: f64,
    /// The free set it was formed on.
    free: Vec<usize>,
    /// S_ff factored.
    lu: NewtonFactor,
    /// Rows 0 and 1 of the full S (all columns), for the joint rows at the returned state.
    joint: DMatrix<f64>,
}

/// The cached Newton matrix, with the storage it is formed in.
#[derive(Default)]
pub struct Jacobian {
    /// The matrix the iterations use (kept across steps).
    pub cache: Option<NewtonMatrix>,
    /// Scratch of the full iteration matrix.
    full: Option<DMatrix<f64>>,
}

impl Jacobian {
    /// S on the free rows and columns at the iterate `st`, factored, as the cached matrix.
    fn form(&mut self, sys: &System, st: &State) {
        let n = sys.model.dofs();
        let full = match &mut self.full {
            Some(f) if f.nrows() == n => f,
            slot => slot.insert(DMatrix::zeros(n, n)),
        };
        let (bp, gp) = sys.weights;
        let w = JacobianWeights {
            q: bp,
            v: gp,
            a: 1.0,
        };
        sys.model.residual_jacobian(&st.q, &st.v, &st.acc, w, full);
        let lu = NewtonFactor::new(full, sys.free, !sys.model.geometric_stiffening());
        self.cache = Some(NewtonMatrix {
            h: sys.h,
            free: sys.free.to_vec(),
            lu,
            joint: full.rows(0, 2).into_owned(),
        });
    }
}

/// When the Newton matrix is re-formed within a step, and when Broyden's updates apply.
struct Refresh {
    /// Matrices formed in this step.
    refreshes: usize,
    /// The previous iteration's correction (∞ before the first).
    last: f64,
}

impl Refresh {
    /// Whether the cached matrix does not fit a step of `h` on `free` (or there is none).
    fn stale(cache: Option<&NewtonMatrix>, h: f64, free: &[usize]) -> bool {
        match cache {
            // Grid steps differ by rounding; S depends smoothly on h, so a relative 1e-6
            // change keeps it (modified Newton corrects the rest).
            Some(c) => (c.h - h).abs() > 1e-6 * h || c.free != free,
            None => true,
        }
    }

    /// Whether the correction `delta` becomes Broyden's: once they have begun in this matrix's
    /// iterations, or once modified Newton's correction is below [`BROYDEN_START`].
    fn broyden(secant: &Secant, delta: &DVector<f64>, sys: &System) -> bool {
        !secant.is_empty() || sys.weights.0 * delta.amax() <= BROYDEN_START * sys.scale
    }

    /// After an iteration that did not converge, with correction `size`: whether to re-form S
    /// at the current iterate (full Newton); remembers `size` as the last correction.
    fn after(&mut self, size: f64, iterations: usize) -> bool {
        let fresh = (size > POOR_CONTRACTION * self.last || iterations == SLOW_ITERATIONS)
            && self.refreshes < MAX_REFRESHES;
        self.last = size;
        fresh
    }
}

/// What a converged Newton iteration reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Iterations of the step.
    pub iterations: usize,
    /// β′·max|ΔQ̈| of the last correction \[m or rad\].
    pub correction: f64,
    /// Largest |r_i| on the free rows at the last iterate evaluated (before its correction)
    /// \[N or N·m\].
    pub residual: f64,
}

/// The result of [`Newton::solve`].
pub struct Solution {
    /// Its report.
    pub report: Report,
    /// Whether the step formed a Newton matrix.
    pub refreshed: bool,
    /// Rows 0 and 1 of r + F at the returned state \[N or N·m\].
    pub joint_rows: [f64; 2],
}

/// Scratch of the residual: the evaluation, r, and the correction.
struct Scratch {
    work: Evaluation,
    res: DVector<f64>,
    delta: DVector<f64>,
}

/// Newton's method with its cached matrix, scratch and work counters.
#[derive(Default)]
pub struct Newton {
    /// The Newton matrix.
    pub jacobian: Jacobian,
    /// Scratch (reused across steps).
    scratch: Option<Scratch>,
    /// The corrections of the current step since Broyden's updates began (reused storage).
    secant: Secant,
    /// Iterations so far.
    pub iterations: usize,
    /// Newton matrices formed so far.
    pub jacobians: usize,
}

impl Newton {
    /// Solves `sys` from the iterate `acc1` (Q̈_{n+1}, overwritten by the solution) until
    /// `test` holds; `out` holds the state at t_{n+1} of the last iterate.
    pub fn solve(
        &mut self,
        sys: &System,
        test: &Convergence,
        acc1: &mut [f64],
        out: &mut State,
    ) -> Result<Solution, StepError> {
        let n = sys.model.dofs();
        let mut sc = match self.scratch.take() {
            Some(sc) if sc.res.len() == n => sc,
            _ => Scratch {
                work: Evaluation::zeros(n),
                res: DVector::zeros(n),
                delta: DVector::zeros(n),
            },
        };
        let r = self.iterate(sys, test, acc1, out, &mut sc);
        self.scratch = Some(sc);
        r
    }

    /// The loop of [`Newton::solve`].
    fn iterate(
        &mut self,
        sys: &System,
        test: &Convergence,
        acc1: &mut [f64],
        out: &mut State,
        sc: &mut Scratch,
    ) -> Result<Solution, StepError> {
        let mut refresh = Refresh {
            refreshes: 0,
            last: f64::INFINITY,
        };
        let mut iterations = 0;
        self.secant.clear();
        loop {
            (sys.update)(acc1, out);
            let stale = Refresh::stale(self.jacobian.cache.as_ref(), sys.h, sys.free);
            if stale {
                self.jacobian.form(sys, out);
                self.jacobians += 1;
                refresh.refreshes += 1;
            }
            let residual = self.correction(sys, out, sc, stale)?;
            iterations += 1;
            self.iterations += 1;
            let size = sys.weights.0 * sc.delta.amax();
            if !size.is_finite() {
                return Err(failure(sys, iterations, size, residual));
            }
            for (r, &i) in sys.free.iter().enumerate() {
                acc1[i] += sc.delta[r];
            }
            if test.converged(&sc.delta, acc1, sys.free)
                || test.stalled(iterations, size, refresh.last)
            {
                (sys.update)(acc1, out);
                return Ok(Solution {
                    report: Report {
                        iterations,
                        correction: size,
                        residual,
                    },
                    refreshed: refresh.refreshes > 0,
                    joint_rows: self.joint_rows(sys, sc),
                });
            }
            if iterations >= MAX_ITERATIONS {
                return Err(failure(sys, iterations, size, residual));
            }
            if refresh.after(size, iterations) {
                self.jacobian.cache = None; // re-form S at the current iterate (full Newton)
            }
        }
    }

    /// The correction ΔQ̈ = −S⁻¹·r at the iterate `out` into `sc.delta` (Broyden's where
    /// [`Refresh::broyden`] says), `stale`: S was just formed; returns max|r_i| on the free rows.
    fn correction(
        &mut self,
        sys: &System,
        out: &State,
        sc: &mut Scratch,
        stale: bool,
    ) -> Result<f64, StepError> {
        sys.model
            .residual_into(&out.q, &out.v, &out.acc, sys.f, &mut sc.work, &mut sc.res);
        if sc.delta.len() != sys.free.len() {
            sc.delta.resize_vertically_mut(sys.free.len(), 0.0);
        }
        for (r, &i) in sys.free.iter().enumerate() {
            sc.delta[r] = -sc.res[i];
        }
        let residual = sc.delta.amax();
        let cache = self.jacobian.cache.as_ref().expect("formed when stale");
        if !cache.lu.solve_mut(&mut sc.delta) {
            return Err(StepError::SingularMass { t: sys.t });
        }
        if stale {
            self.secant.clear();
        }
        // (modified Newton until the correction is small, then Broyden)
        if Refresh::broyden(&self.secant, &sc.delta, sys) {
            self.secant.correct(&mut sc.delta);
        }
        Ok(residual)
    }

    /// The joint rows at the returned state: those evaluated at the last iterate plus the
    /// first-order change S·Δ of its (sub-tolerance) correction.
    fn joint_rows(&self, sys: &System, sc: &Scratch) -> [f64; 2] {
        let cache = self.jacobian.cache.as_ref().expect("formed in the loop");
        let full = &cache.joint;
        let mut rows = [sc.res[0] + sys.f[0], sc.res[1] + sys.f[1]];
        for (k, row) in rows.iter_mut().enumerate() {
            for (r, &i) in sys.free.iter().enumerate() {
                *row += full[(k, i)] * sc.delta[r];
            }
        }
        rows
    }
}

/// The error of an iteration that did not converge.
fn failure(sys: &System, iterations: usize, correction: f64, residual: f64) -> StepError {
    StepError::Newton {
        t: sys.t,
        iterations,
        correction,
        residual,
    }
}
