//! Step-size control of generalized-α by a local error estimate (`solver.rtol`).
//!
//! # The estimate
//! With a_n the method's acceleration-like variable, a second-order approximation of Q̈ at
//! the shifted time t_n + δ·h, δ = ½ − γ (Arnold & Brüls 2007; γ = ½ + α_f − α_m), the
//! displacement update Q_{n+1} = Q_n + h·Q̇_n + h²((½ − β)·a_n + β·a_{n+1}) expanded in h
//! against the exact q(t_n + h) leaves the local error
//!
//! e = (β − γ/2 + 1/12)·h³·q⃛ + O(h⁴) ≈ (β − γ/2 + 1/12)·h²·(a_{n+1} − a_n)   \[m or rad\],
//!
//! the generalized-α form of Zienkiewicz & Xie's (1991) Newmark estimate
//! (β − 1/6)·h²·(Q̈_{n+1} − Q̈_n), to which it reduces at γ = ½ (Géradin & Cardona 2001,
//! *Flexible Multibody Dynamics*, ch. 11, use the same difference to the second-order
//! predictor). The coefficient comes from the stepper ([`super::Stepper::error_coefficient`]):
//! 0.0840 at ρ∞ = 0.9, 1/12 at ρ∞ = 1. The velocity update is third-order locally
//! (γ + δ = ½), so the displacement carries the leading error.
//!
//! Where the estimate exceeds the coordinate's own increment |Q_{n+1,i} − Q_{n,i}| over the
//! step, the step does not resolve that coordinate's motion (h·ω ≫ 1 for a mode of amplitude
//! A: the Taylor estimate c·h²·ω²·A overstates the displacement error, which is bounded by the
//! mode's own excursion), and the increment itself is the error, measured per step against
//! rtol·S (unresolved content does not accumulate as a phase error: ρ∞ damps it). Where the
//! step resolves the motion this never applies (the increment is O(h), the error O(h³); it
//! takes h·ω ≳ 3). So a mode whose excursion is below the tolerance (the highest modes of a
//! stiff beam after a force jump) is left unresolved — damped by ρ∞ and reported
//! ([`crate::simulate::unresolved_modes_warning`]) — instead of forcing steps of 1/ω_max for
//! the whole run, while a large unresolved motion still fails the test.
//!
//! # The error scale
//! Each coordinate's error is expressed as a length: elastic displacements as they are, slopes
//! times the element length le (the displacement they make across one element), revolute
//! joint angles times the reach L1 + L2 (the tip displacement they make), prismatic joints as
//! they are. A step is accepted when
//!
//! max_i w_i·|e_i| ≤ rtol·S·h/T (resolved coordinates, below),  S = max(max over the run so far of w_i·|u_i|, [`FLOOR`]·(L1 + L2)),
//!
//! the maximum over the free coordinates (prescribed and clamped ones carry no error), T =
//! [`UNIT_TIME`] = 1 s. The tolerance is per unit time (h/T): the local errors of the steps of
//! one second add up (in a vibrating system mostly as phase error) to at most about rtol·S, so
//! rtol is the error per second of run relative to S, and the achieved error falls in
//! proportion to it (h² ∝ rtol for the second-order method). A tolerance per step instead
//! would let the error grow with the number of steps (it measured 1.9 % of the peak deflection
//! at rtol = 1e-3 on the golden RR scene). T is a fixed unit, not the run's duration, so that
//! the steps depend only on the run so far: a run over a prefix of the time (an inverse
//! solver's rows replayed up to where it stopped) takes the same steps. S is a running scale of the elastic displacements: the peak deflection reached
//! so far. The error
//! is measured against the deflection, not against the joint motion, because the deflection is
//! the small quantity the toolkit exists to compute (a relative tolerance on the joint angles
//! would allow errors larger than the whole deflection); the floor keeps the tolerance finite
//! at the start of a run from rest and on a stiff arm whose deflection stays near zero.
//!
//! # The controller
//! After a step with error ratio r = max_i w_i|e_i| / (rtol·S·h/T) (∝ h²): rejected if r > 1
//! and h > h_min, retried with h·max(0.2, 0.9·r^(−1/2)); accepted otherwise, the next proposal
//! h·min(2, 0.9·r^(−1/2)), kept unchanged while that factor is below 1.25 (so that the cached
//! Newton matrix, which depends on h, is reused). Within a grid interval (t_{i−1}, t_i] the
//! steps are equal, ⌈remaining/h⌉ of them, so the interval ends on t_i exactly and a run at
//! constant accuracy keeps one h. A step at the floor h_floor = max(Δt·[`MIN_STEP_FRACTION`],
//! [`FLOOR_H_OMEGA`]/ω_max) (ω_max = [`highest_locked_frequency`], the highest the run can
//! reach; a step whose Newton iteration fails is still cut below it, down to
//! Δt·[`MIN_STEP_FRACTION`]) whose error is
//! still above the tolerance is accepted and counted
//! ([`ControlStats::below_tolerance`]), and the run reports it with the first time; a run that
//! needs more than [`MAX_STEPS`] steps stops with an error naming the time.
//!
//! # Newton's stopping test under control
//! A Newton correction ΔQ̈ changes Q by β′·ΔQ̈ and Q̇ by γ′·ΔQ̈; the iteration stops when,
//! for every free coordinate, w_i·β′|ΔQ̈_i| ≤ η·rtol·S·h/T and w_i·γ′|ΔQ̈_i| ≤ η·rtol·S_v·h/T, with
//! η = [`NEWTON_FRACTION`] and S_v = max(the running peak of w_i·|u̇_i| over the elastic
//! coordinates, S·2π/T, T = 1 s) the velocity scale ([`Controller::newton_tolerance`]): Newton's error is
//! a small fraction of the error the step is allowed, in both displacement and velocity, and no
//! absolute floor takes over at small h.

pub use super::newton::NewtonTolerance;
use super::state::State;
use crate::model::Model;

/// The unit of the tolerance per unit time \[s\]: 1 (rtol is the error per second of run).
pub const UNIT_TIME: f64 = 1.0;
/// The floor of the error scale, relative to the reach L1 + L2: 1e-4 (0.1 mm on a 1 m arm).
/// Below it a deflection is not resolved relatively: the tolerance is rtol of this length.
pub const FLOOR: f64 = 1e-4;
/// Newton's error relative to the step's error tolerance: 0.01 (two digits below the local
/// error the controller allows, so that Newton's part of the error is invisible in it).
pub const NEWTON_FRACTION: f64 = 0.01;
/// The smallest step, relative to the grid step Δt: 2⁻²⁰ ≈ 1e-6 (10 ns on a 10 ms grid).
pub const MIN_STEP_FRACTION: f64 = 1.0 / (1u64 << 20) as f64;
/// The step floor relative to the highest free frequency: h ≥ 0.25/ω_max
/// ([`Controller::floor_at`]). Below it the step would resolve the highest modes' phase, which
/// an undamped arm rings at after every held-force jump; at h·ω_max = 0.25 generalized-α damps
/// them (ρ∞ < 1) and their amplitude bounds the error. Steps at the floor whose error is still
/// above the tolerance are accepted and reported, as at the minimum step.
pub const FLOOR_H_OMEGA: f64 = 0.25;
/// Steps a controlled run may take in all: 10⁶ (10 to 20 s of implicit steps on the 5- to
/// 10-element scenes); beyond, the run stops with an error naming the time. With the floor
/// [`FLOOR_H_OMEGA`]/ω_max an undamped arm ringing at its highest modes (the golden scene
/// `pinocchio/rr_circle_plain.toml`: 1.9e5 steps at the floor) completes with a warning instead.
pub const MAX_STEPS: usize = 1_000_000;
/// Steps below half the floor a run may take (a failed Newton iteration cuts the step below
/// the floor; the golden scenes take at most 140 such steps); beyond, a failed Newton
/// iteration below the floor stops the run, naming the time (a drive that throws the arm,
/// such as a force growing as exp(1000·t), would otherwise creep on at nanosecond steps).
pub const MAX_BELOW_FLOOR: usize = 1000;
/// Safety factor of the step proposal.
const SAFETY: f64 = 0.9;
/// Largest growth and shrink factors of one proposal.
const GROW: f64 = 2.0;
const SHRINK: f64 = 0.2;
/// A proposed growth below this factor keeps the step (and the cached Newton matrix).
const KEEP: f64 = 1.25;

/// The highest natural frequency of link 2 with the joints locked \[rad/s\] where it is
/// highest over the joint motion, the ω_max of the step floor [`FLOOR_H_OMEGA`]/ω_max: the
/// clamped beam's for an R joint 2 (its elastic block does not depend on the joint
/// coordinates), every node free for the paper's hub clamp (d2 = L2), the shortest free part of
/// the aligned hub (d2 just above d_min). A function of the model alone, so that a run and the
/// trials of an inverse solver over the same forces take the same steps. 0 without elastic
/// coordinates or where the eigenproblem fails (no floor).
pub fn highest_locked_frequency(model: &Model) -> f64 {
    if model.elements == 0 {
        return 0.0;
    }
    let q2 = match model.min_free_length() {
        _ if model.is_revolute(1) => 0.0,
        Some(d_min) => d_min * (1.0 + 1e-3),
        None => model.geometry.l2,
    };
    crate::modes::natural_frequencies(model, 0.0, q2)
        .ok()
        .and_then(|w| w.last().copied())
        .unwrap_or(0.0)
}

/// The setting of a controlled run: `solver.rtol`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// The local error tolerance relative to the error scale \[1\], 0 < rtol < 1.
    pub rtol: f64,
}

/// What a controlled run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error above the tolerance).
    pub rejected: usize,
    /// Steps accepted at the minimum step with the error still above the tolerance, and the
    /// time \[s\] of the first.
    pub below_tolerance: (usize, f64),
    /// The local error those steps admitted beyond the tolerance \[m\]: Σ (r − 1)·rtol·S·h/T
    /// over them (r the step's error ratio, S the error scale at the step).
    pub beyond_tolerance: f64,
    /// The time integrated by the accepted steps \[s\].
    pub elapsed: f64,
    /// Accepted steps below half the floor (cut there by failed Newton iterations; at most
    /// [`MAX_BELOW_FLOOR`]).
    pub below_floor: usize,
    /// Largest and smallest accepted step \[s\] (events excluded).
    pub h_max: f64,
    /// Smallest accepted step \[s\].
    pub h_min: f64,
}

/// The step-size controller of one run (module docs). Cloned for an inverse solver's trials
/// from one accepted state, so that each trial starts from the same proposal.
#[derive(Clone, Debug)]
pub struct Controller {
    rtol: f64,
    coefficient: f64,
    /// Length per unit of each coordinate \[m per m or rad\].
    weight: Vec<f64>,
    /// First elastic coordinate (2).
    elastic: usize,
    floor: f64,
    /// Running peaks of w_i·|u_i| \[m\] and w_i·|u̇_i| \[m/s\] over the elastic coordinates.
    peak_q: f64,
    peak_v: f64,
    /// 2π/T \[1/s\], T = [`UNIT_TIME`]: the floor of the velocity scale.
    slowest: f64,
    /// T = [`UNIT_TIME`] \[s\]: the unit of the tolerance per unit time.
    unit_time: f64,
    /// The proposed step \[s\].
    h: f64,
    /// The smallest step \[s\]: Δt·[`MIN_STEP_FRACTION`] (a failed Newton iteration may go
    /// down to it).
    h_min: f64,
    /// The smallest step the error test asks for \[s\]: h_min, raised by [`Controller::floor_at`].
    h_floor: f64,
    stats: ControlStats,
}

impl Controller {
    /// A controller for `model` at `control`, for the stepper's error coefficient
    /// `coefficient` (module docs), on a grid of step `dt` \[s\] (the first proposal, and the
    /// unit of the minimum step).
    pub fn new(model: &Model, control: Control, coefficient: f64, dt: f64) -> Controller {
        let n = model.dofs();
        let reach = model.geometry.l1 + model.geometry.l2;
        let le = if model.elements > 0 {
            model.element_length()
        } else {
            0.0
        };
        let weight = (0..n)
            .map(|i| match i {
                0 | 1 if model.is_revolute(i) => reach,
                0 | 1 => 1.0,
                i if i % 2 == 0 => 1.0,
                _ => le,
            })
            .collect();
        Controller {
            rtol: control.rtol,
            coefficient,
            weight,
            elastic: 2,
            floor: FLOOR * reach,
            peak_q: 0.0,
            peak_v: 0.0,
            slowest: 2.0 * std::f64::consts::PI / UNIT_TIME,
            unit_time: UNIT_TIME,
            h: dt,
            h_min: dt * MIN_STEP_FRACTION,
            h_floor: dt * MIN_STEP_FRACTION,
            stats: ControlStats {
                h_min: f64::INFINITY,
                ..ControlStats::default()
            },
        }
    }

    /// Raises the smallest step the error test asks for to [`FLOOR_H_OMEGA`]/ω_max (a failed
    /// Newton iteration still halves below it), `omega_max` \[rad/s\]
    /// ([`highest_locked_frequency`]; none when it is 0 or not finite).
    pub fn floor_at(&mut self, omega_max: f64) {
        if omega_max.is_finite() && omega_max > 0.0 {
            self.h_floor = self.h_min.max(FLOOR_H_OMEGA / omega_max);
        }
    }

    /// The floor of the error test's step \[s\] ([`Controller::floor_at`]).
    pub fn floor_step(&self) -> f64 {
        self.h_floor
    }

    /// The error the tolerance allows over the time integrated so far \[m\]: rtol·S·t/T.
    pub fn budget(&self) -> f64 {
        self.rtol * self.scale() * self.stats.elapsed / self.unit_time
    }

    /// The error scale S \[m\].
    pub fn scale(&self) -> f64 {
        self.peak_q.max(self.floor)
    }

    /// Raises the running peaks to the elastic coordinates of `s`.
    pub fn observe(&mut self, s: &State) {
        for i in self.elastic..s.q.len() {
            let w = self.weight[i];
            self.peak_q = self.peak_q.max(w * s.q[i].abs());
            self.peak_v = self.peak_v.max(w * s.v[i].abs());
        }
    }

    /// The error ratio r of the step `a` → `b` of length `h` on the `free` coordinates: the
    /// largest w_i·|e_i| over rtol·S·h/T (S including `b`'s deflection). NaN counts as
    /// infinite.
    pub fn error(&self, a: &State, b: &State, h: f64, free: &[usize]) -> f64 {
        let mut peak = self.peak_q;
        for i in self.elastic..b.q.len() {
            peak = peak.max(self.weight[i] * b.q[i].abs());
        }
        let c = self.coefficient * h * h;
        let per_step = self.rtol * peak.max(self.floor);
        let tol = per_step * h / self.unit_time;
        let mut r: f64 = 0.0;
        for &i in free {
            let e = (c * (b.a[i] - a.a[i])).abs();
            let inc = (b.q[i] - a.q[i]).abs();
            let ri = if e <= inc {
                self.weight[i] * e / tol
            } else {
                self.weight[i] * inc / per_step
            };
            if !ri.is_finite() {
                return f64::INFINITY;
            }
            r = r.max(ri);
        }
        r
    }

    /// The step to take from a time `remaining` \[s\] before the end of the grid interval:
    /// `remaining` divided into ⌈remaining/h⌉ equal steps.
    pub fn next_step(&self, remaining: f64) -> f64 {
        if self.h >= remaining * (1.0 - 1e-9) {
            return remaining;
        }
        let k = (remaining / self.h - 1e-6).ceil().max(1.0);
        remaining / k
    }

    /// Records a step of `h` to `b` with error ratio `r`: `true` if it is accepted (r ≤ 1, or
    /// h at the minimum), with the running peaks raised to `b` and the proposal for the next
    /// step updated; `false` if it is to be retried with [`Controller::next_step`] (the
    /// proposal shrunk).
    pub fn judge(&mut self, h: f64, r: f64, b: &State) -> bool {
        let t = b.t;
        let factor = |r: f64| {
            if r > 0.0 { SAFETY * r.powf(-0.5) } else { GROW }
        };
        if r > 1.0 && h > self.h_floor * (1.0 + 1e-9) {
            self.stats.rejected += 1;
            self.h = (h * factor(r).max(SHRINK)).max(self.h_floor);
            return false;
        }
        if r > 1.0 {
            if self.stats.below_tolerance.0 == 0 {
                self.stats.below_tolerance.1 = t;
            }
            self.stats.below_tolerance.0 += 1;
            let mut peak = self.peak_q;
            for i in self.elastic..b.q.len() {
                peak = peak.max(self.weight[i] * b.q[i].abs());
            }
            self.stats.beyond_tolerance +=
                (r - 1.0) * self.rtol * peak.max(self.floor) * h / self.unit_time;
        }
        self.observe(b);
        self.stats.accepted += 1;
        self.stats.elapsed += h;
        if h < 0.5 * self.h_floor {
            self.stats.below_floor += 1;
        }

        self.stats.h_max = self.stats.h_max.max(h);
        self.stats.h_min = self.stats.h_min.min(h);
        let f = factor(r).min(GROW);
        // (a step cut short by the end of its interval proposes from the longer proposal)
        let base = h.max(self.h);
        if f >= KEEP {
            self.h = base * f;
        } else if f < 1.0 {
            self.h = h * f;
        } else {
            self.h = base;
        }
        self.h = self.h.max(self.h_floor);
        true
    }

    /// After a failed step (Newton did not converge, or a non-physical jump): shrinks the
    /// proposal by 4; `false` if the step was already at the minimum, or below the floor with
    /// [`MAX_BELOW_FLOOR`] such steps taken.
    pub fn shrink(&mut self, h: f64) -> bool {
        if h <= self.h_min * (1.0 + 1e-9)
            || (h < self.h_floor && self.stats.below_floor >= MAX_BELOW_FLOOR)
        {
            return false;
        }
        self.stats.rejected += 1;
        self.h = (0.25 * h).max(self.h_min);
        true
    }

    /// Whether the run has taken [`MAX_STEPS`] steps.
    pub fn exhausted(&self) -> bool {
        self.stats.accepted >= MAX_STEPS
    }

    /// Newton's tolerances for a step of `h` from `s` (module docs), with a floor of 64 ulps
    /// of each coordinate (the size of its rounding in the update).
    pub fn newton_tolerance(&self, s: &State, h: f64) -> NewtonTolerance {
        let unit = NEWTON_FRACTION * self.rtol * h / self.unit_time;
        let sq = unit * self.scale();
        let sv = unit * self.peak_v.max(self.scale() * self.slowest);
        let ulps = 64.0 * f64::EPSILON;
        let q = (0..s.q.len())
            .map(|i| {
                let w = self.weight[i].max(f64::MIN_POSITIVE);
                (sq / w).max(ulps * s.q[i].abs())
            })
            .collect();
        let v = (0..s.q.len())
            .map(|i| {
                let w = self.weight[i].max(f64::MIN_POSITIVE);
                (sv / w).max(ulps * s.v[i].abs())
            })
            .collect();
        NewtonTolerance { q, v }
    }

    /// What the run did so far.
    pub fn stats(&self) -> ControlStats {
        self.stats
    }

    /// The local error tolerance rtol \[1\].
    pub fn rtol(&self) -> f64 {
        self.rtol
    }
}
