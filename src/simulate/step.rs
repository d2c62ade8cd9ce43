//! The driver's steps from the current state to a target time: the step proposed (the
//! controller's, or the whole span), its acceptance (retried shorter where Newton fails, where
//! a coordinate jumps by more than [`MAX_INCREMENT`], or where the controller finds its error
//! above the tolerance), the hub events it crosses located and applied, and each accepted
//! step booked.

use super::error::SimError;
use super::events::{
    Crossing, EVENT_TOLERANCE, MAX_EVENT_ITERATIONS, Root, Tolerance, crossing, illinois,
};
use super::outcome::Outcome;
use super::simulation::Simulation;
use crate::integrate::control::Controller;
use crate::integrate::{State, StepContext, StepError, Stepper};

/// Largest change of any coordinate in one integrator step, relative to max(1, L1 + L2)
/// \[m or rad\]: 0.2. Larger jumps make the driver halve the step (see [`MAX_HALVINGS`]).
pub const MAX_INCREMENT: f64 = 0.2;
/// At most 2^6 = 64 halvings of a step.
pub const MAX_HALVINGS: u32 = 6;

/// What becomes of a trial step.
enum Verdict {
    /// Accepted: the state it reached.
    Accept(State),
    /// Retried with this step \[s\].
    Retry(f64),
}

/// The rule that accepts a trial step from `s` within the `span` to `t_end` \[s\].
///
/// A step whose Newton iteration fails, or that moves a coordinate by more than
/// [`MAX_INCREMENT`] (`limit`; a sign that Newton found a non-physical root), is retried in
/// halves, down to 1/2^[`MAX_HALVINGS`] of the span (under control: in quarters down to the
/// controller's minimum step, and a step above the error tolerance is retried at the
/// controller's shorter step).
struct Acceptance<'s> {
    s: &'s State,
    span: f64,
    t_end: f64,
    limit: f64,
}

impl Acceptance<'_> {
    /// The verdict on the trial `step` of `h` \[s\] at fixed steps.
    fn fixed(
        &self,
        stepper: &mut dyn Stepper,
        step: Result<State, StepError>,
        h: f64,
    ) -> Result<Verdict, SimError> {
        let can_halve = h > self.span / (1u64 << MAX_HALVINGS) as f64;
        match step {
            Ok(t) => {
                if largest_change(self.s, &t) <= self.limit || !can_halve {
                    return Ok(Verdict::Accept(t));
                }
                stepper.reset();
                Ok(Verdict::Retry(h * 0.5))
            }
            Err(StepError::Newton { .. }) if can_halve => {
                stepper.reset();
                Ok(Verdict::Retry(h * 0.5))
            }
            Err(e) => Err(e.into()),
        }
    }

    /// The verdict on the trial `step` of `h` \[s\] under the step controller `c` (`free`: the
    /// free coordinates, on which it measures the error).
    fn controlled(
        &self,
        c: &mut Controller,
        stepper: &mut dyn Stepper,
        step: Result<State, StepError>,
        h: f64,
        free: &[usize],
    ) -> Result<Verdict, SimError> {
        match step {
            Ok(mut t) => {
                if h == self.span {
                    t.t = self.t_end;
                }
                if largest_change(self.s, &t) > self.limit && c.shrink(h) {
                    let h = c.next_step(self.span);
                    stepper.reset();
                    return Ok(Verdict::Retry(h));
                }
                let r = c.error(self.s, &t, h, free);
                if c.judge(h, r, &t) {
                    return Ok(Verdict::Accept(t));
                }
                Ok(Verdict::Retry(c.next_step(self.span)))
            }
            Err(StepError::Newton { .. }) if c.shrink(h) => {
                let h = c.next_step(self.span);
                stepper.reset();
                Ok(Verdict::Retry(h))
            }
            Err(e) => Err(e.into()),
        }
    }
}

/// The largest change max_i |Q_i(b) − Q_i(a)| of a coordinate \[m or rad\].
fn largest_change(a: &State, b: &State) -> f64 {
    b.q.iter()
        .zip(&a.q)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The step proposed from `s` towards `t_end` \[s\]: the controller's (which also sets the
/// stepper's Newton tolerances for it; [`SimError::StepLimit`] once it has taken its limit of
/// steps), or the whole span.
fn proposal(
    control: Option<&Controller>,
    stepper: &mut dyn Stepper,
    s: &State,
    t_end: f64,
) -> Result<f64, SimError> {
    let span = t_end - s.t;
    let Some(c) = control else {
        return Ok(span);
    };
    if c.exhausted() {
        return Err(SimError::StepLimit {
            t: s.t,
            steps: c.stats().accepted,
            rtol: c.rtol(),
        });
    }
    let h = c.next_step(span);
    stepper.set_newton_tolerance(Some(c.newton_tolerance(s, h)));
    Ok(h)
}

/// The warning of a hub event whose location stopped at the iteration cap.
fn event_warning(root: &Root<State>, c: &Crossing, l2: f64) -> String {
    format!(
        "the hub event at t = {} s (d2 = {} m) was located to |d2 − {}| = {:.3e} m after {} iterations, above the tolerance {:.3e} m",
        crate::expr::Short(root.value.t),
        crate::expr::Short(root.value.q[1]),
        crate::expr::Short(c.target),
        root.g.abs(),
        root.iterations,
        EVENT_TOLERANCE * l2
    )
}

impl Simulation<'_> {
    /// Advances `s` to `t_end`, locating and applying hub events on the way, and books the
    /// work of the joint forces and the damping dissipation.
    ///
    /// Under step control the steps to `t_end` are the controller's ([`Controller`]); else
    /// one step of the whole span (halved where it fails).
    pub(super) fn advance(
        &mut self,
        stepper: &mut dyn Stepper,
        s: &mut State,
        t_end: f64,
        force: &dyn Fn(f64) -> [f64; 2],
        out: &mut Outcome,
    ) -> Result<(), SimError> {
        let mut control = self.controller.take();
        let r = self.advance_with(stepper, s, t_end, force, out, control.as_mut());
        self.controller = control;
        r
    }

    /// [`Simulation::advance`] with the step controller `control` taken out of the driver.
    fn advance_with(
        &mut self,
        stepper: &mut dyn Stepper,
        s: &mut State,
        t_end: f64,
        force: &dyn Fn(f64) -> [f64; 2],
        out: &mut Outcome,
        mut control: Option<&mut Controller>,
    ) -> Result<(), SimError> {
        // hub events looked for in a row at most (a run of steps or, under control, of events)
        let cap = 4 * (self.model.elements + 2);
        let (mut guard, mut events_here) = (0, 0);
        while s.t < t_end {
            guard += 1;
            let h = proposal(control.as_deref(), stepper, s, t_end)?;
            let free = self.free();
            let fixed = |t: f64| self.fixed(t);
            let ctx = StepContext {
                free: &free,
                fixed: &fixed,
                force,
            };
            let (trial, h) =
                self.accepted_step(stepper, s, h, t_end, &ctx, control.as_deref_mut())?;
            let detect = if control.is_some() {
                events_here < cap
            } else {
                guard < cap
            };
            let event = if self.clamp.hub && detect {
                crossing(self.model, self.clamp.clamped, trial.t, trial.q[1])?
            } else {
                None
            };
            let Some(c) = event else {
                self.book(s, &trial, force, stepper.joint_rows(), out);
                *s = trial;
                continue;
            };
            let root = self.locate(stepper, s, h, trial, &c, &ctx)?;
            if !root.converged {
                out.warnings
                    .push(event_warning(&root, &c, self.model.geometry.l2));
            }
            self.book(s, &root.value, force, stepper.joint_rows(), out);
            *s = root.value;
            stepper.reset();
            events_here += 1;
            let event = self.clamp.apply(self.model, s, &c);
            self.power = None;
            out.hub_work += event.energy;
            out.events.push(event);
            self.restart(s, force(s.t))?;
        }
        Ok(())
    }

    /// The accepted step from `s` towards `t_end` \[s\], trying `h` first ([`Acceptance`]):
    /// the state it reached and its length.
    fn accepted_step(
        &self,
        stepper: &mut dyn Stepper,
        s: &State,
        mut h: f64,
        t_end: f64,
        ctx: &StepContext,
        mut control: Option<&mut Controller>,
    ) -> Result<(State, f64), SimError> {
        let g = &self.model.geometry;
        let rule = Acceptance {
            s,
            span: t_end - s.t,
            t_end,
            limit: MAX_INCREMENT * (g.l1 + g.l2).max(1.0),
        };
        loop {
            let step = stepper.step(self.model, s, h, ctx);
            // a drive that is not finite where the step evaluated it stops the run there
            // (halving would only creep towards a pole)
            self.drive_failure()?;
            let verdict = match control.as_deref_mut() {
                Some(c) => rule.controlled(c, stepper, step, h, ctx.free)?,
                None => rule.fixed(stepper, step, h)?,
            };
            match verdict {
                Verdict::Accept(t) => return Ok((t, h)),
                Verdict::Retry(shorter) => h = shorter,
            }
        }
    }

    /// The state at the hub event `c` inside the step of `h` \[s\] from `s` that reached
    /// `trial`: the Illinois method on the step length τ ∈ (0, h) for d2(s.t + τ) = target.
    fn locate(
        &self,
        stepper: &mut dyn Stepper,
        s: &State,
        h: f64,
        trial: State,
        c: &Crossing,
        ctx: &StepContext,
    ) -> Result<Root<State>, SimError> {
        let tol = Tolerance {
            g: EVENT_TOLERANCE * self.model.geometry.l2,
            x: 1e-14 * h.max(1e-300),
            max_iterations: MAX_EVENT_ITERATIONS,
        };
        let g = |tau: f64| -> Result<(f64, State), SimError> {
            let st = stepper.step(self.model, s, tau, ctx);
            self.drive_failure()?;
            let st = st?;
            Ok((st.q[1] - c.target, st))
        };
        let (g0, gh) = (s.q[1] - c.target, trial.q[1] - c.target);
        illinois(g, (0.0, g0), (h, gh), trial, tol)
    }
}
