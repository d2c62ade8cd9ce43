//! The solver grid of a run: its times t_i and the integrator steps per grid step.

use crate::integrate::control::Control;

/// Grid and integrator settings of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// T \[s\].
    pub duration: f64,
    /// m.
    pub steps: usize,
    /// Integrator steps per grid step (fixed steps; unused under `control`).
    pub substeps: usize,
    /// Steps chosen by accuracy at this setting (`solver.rtol`) instead of `substeps`, for a
    /// stepper that estimates its error ([`crate::integrate::Stepper::error_coefficient`]).
    pub control: Option<Control>,
    /// Grid steps of Δt = T/m before t = 0 (the stable inverse's pre-actuation window; the
    /// run starts at −before·Δt).
    pub before: usize,
    /// Grid steps of Δt after t = T (its post-actuation window).
    pub after: usize,
}

impl Grid {
    /// The grid \[0, T\] of `steps` steps with `substeps` integrator steps each.
    pub fn new(duration: f64, steps: usize, substeps: usize) -> Grid {
        Grid {
            duration,
            steps,
            substeps,
            control: None,
            before: 0,
            after: 0,
        }
    }
    /// All its grid steps, the windows' included.
    pub fn total(&self) -> usize {
        self.before + self.steps + self.after
    }
    /// t_i, i = 0…total: −(before − i)·Δt before 0, i′·T/m on \[0, T\] (i′ = i − before,
    /// the last exactly T), T + (i′ − m)·Δt after it — the times of the stable inverse's
    /// rows, to the bit.
    pub fn time(&self, i: usize) -> f64 {
        let dt = crate::time_grid::TimeGrid::new(self.duration, self.steps).dt();
        if i < self.before {
            return -((self.before - i) as f64) * dt;
        }
        let j = i - self.before;
        if j > self.steps {
            self.duration + (j - self.steps) as f64 * dt
        } else if j == self.steps {
            self.duration
        } else {
            self.duration * j as f64 / self.steps as f64
        }
    }
}
