//! An explicit adaptive reference: Dormand–Prince 5(4) from `ode_solvers`, on the first-order
//! form y = (Q_free, Q̇_free), ẏ = (Q̇_free, Q̈_free) with Q̈_free from M_ff·Q̈_free = −r_f
//! (paper eq. 2 solved for the accelerations). For non-stiff cross-checks and high-accuracy
//! reference runs: on a stiff beam its step is bounded by the highest elastic mode.

use super::error::{StepError, check_finite};
use super::state::State;
use super::stepper::{Counters, StepContext, Stepper};
use crate::model::Model;
use ode_solvers::{DVector as OdeVector, Dopri5, OutputType, System};

/// Step cap of one grid step; the stiffness heuristic of `ode_solvers` is switched off (a
/// reference run is meant to resolve every mode, however many steps that takes).
const MAX_STEPS: u32 = 100_000_000;

/// Which Dormand–Prince pair.
///
/// Only 5(4): `ode_solvers` 0.6.2's `Dop853` was tried and rejected — on a 6-element arm its
/// step count grew like tol^(−1/2) (6.6 million steps for 0.05 s at rtol 1e-12, against 1 255
/// for `Dopri5` at 1e-10, with the same answer) and with Rayleigh damping it produced
/// non-finite stages (a singular mass matrix at the trial state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pair {
    /// 5(4), `ode_solvers::Dopri5`.
    Dopri5,
}

/// The explicit stepper with its tolerances.
pub struct Explicit {
    pair: Pair,
    rtol: f64,
    atol: f64,
    counters: Counters,
}

impl Explicit {
    /// The Dormand–Prince `pair` with relative tolerance `rtol` and absolute tolerance `atol`.
    pub fn new(pair: Pair, rtol: f64, atol: f64) -> Explicit {
        Explicit {
            pair,
            rtol,
            atol,
            counters: Counters::default(),
        }
    }
}

struct Rhs<'a> {
    model: &'a Model,
    ctx: &'a StepContext<'a>,
    template: &'a State,
    failed: std::rc::Rc<std::cell::Cell<bool>>,
}

impl Rhs<'_> {
    fn full_state(&self, t: f64, y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let nf = self.ctx.free.len();
        let (mut q, mut v, mut acc) = (
            self.template.q.clone(),
            self.template.v.clone(),
            vec![0.0; self.template.q.len()],
        );
        for (i, qi, vi, ai) in (self.ctx.fixed)(t) {
            q[i] = qi;
            v[i] = vi;
            acc[i] = ai;
        }
        for (r, &i) in self.ctx.free.iter().enumerate() {
            q[i] = y[r];
            v[i] = y[nf + r];
        }
        (q, v, acc)
    }
}

impl System<f64, OdeVector<f64>> for Rhs<'_> {
    fn system(&self, t: f64, y: &OdeVector<f64>, dy: &mut OdeVector<f64>) {
        let nf = self.ctx.free.len();
        let (q, v, mut acc) = self.full_state(t, y.as_slice());
        if self
            .model
            .solve_accelerations(&q, &v, &mut acc, (self.ctx.force)(t), self.ctx.free)
            .is_none()
        {
            self.failed.set(true);
        }
        for (r, &i) in self.ctx.free.iter().enumerate() {
            dy[r] = v[i];
            dy[nf + r] = acc[i];
        }
    }
}

impl Explicit {
    /// The pair's integration of `rhs` from `t0` to `t1` \[s\] from `y0`, first step `h`:
    /// its statistics and final y.
    fn integrate(
        &self,
        rhs: Rhs,
        t0: f64,
        t1: f64,
        h: f64,
        y0: OdeVector<f64>,
    ) -> Result<(ode_solvers::dop_shared::Stats, Option<OdeVector<f64>>), StepError> {
        let err = |e: ode_solvers::dop_shared::IntegrationError| StepError::Explicit {
            t: t0,
            reason: e.to_string(),
        };
        match self.pair {
            Pair::Dopri5 => {
                let mut solver = Dopri5::from_param(
                    rhs,
                    t0,
                    t1,
                    h,
                    y0,
                    self.rtol,
                    self.atol,
                    0.9,
                    0.04,
                    0.2,
                    10.0,
                    h,
                    0.0,
                    MAX_STEPS,
                    u32::MAX,
                    OutputType::Sparse,
                );
                let stats = solver.integrate().map_err(err)?;
                Ok((stats, solver.y_out().last().cloned()))
            }
        }
    }
}

impl Stepper for Explicit {
    fn step(
        &mut self,
        model: &Model,
        s: &State,
        h: f64,
        ctx: &StepContext,
    ) -> Result<State, StepError> {
        let nf = ctx.free.len();
        let t1 = s.t + h;
        let mut y0 = OdeVector::zeros(2 * nf);
        for (r, &i) in ctx.free.iter().enumerate() {
            y0[r] = s.q[i];
            y0[nf + r] = s.v[i];
        }
        let failed = std::rc::Rc::new(std::cell::Cell::new(false));
        let rhs = Rhs {
            model,
            ctx,
            template: s,
            failed: failed.clone(),
        };
        let (stats, y) = self.integrate(rhs, s.t, t1, h, y0)?;
        if failed.get() {
            return Err(StepError::SingularMass { t: s.t });
        }
        self.counters.steps += stats.accepted_steps as usize;
        self.counters.iterations += stats.num_eval as usize;
        self.counters.jacobians += stats.rejected_steps as usize;
        let y = y.ok_or(StepError::Explicit {
            t: s.t,
            reason: "no output".into(),
        })?;
        let rhs = Rhs {
            model,
            ctx,
            template: s,
            failed,
        };
        let (q, v, mut acc) = rhs.full_state(t1, y.as_slice());
        model
            .solve_accelerations(&q, &v, &mut acc, (ctx.force)(t1), ctx.free)
            .ok_or(StepError::SingularMass { t: t1 })?;
        let out = State {
            t: t1,
            a: acc.clone(),
            q,
            v,
            acc,
        };
        check_finite(&out)?;
        Ok(out)
    }

    fn reset(&mut self) {}

    fn counters(&self) -> Counters {
        self.counters
    }

    fn name(&self) -> &'static str {
        match self.pair {
            Pair::Dopri5 => "dopri5",
        }
    }
}
