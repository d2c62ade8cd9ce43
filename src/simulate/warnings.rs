//! The warnings of a run: its energy balance, the step control's limits, modes left
//! unresolved, link 2 turning beyond the linear beam's validity, the tip drawn behind the hub.

use super::outcome::Outcome;
use crate::integrate::State;
use crate::integrate::control::{ControlStats, Controller};
use crate::model::Model;

/// Energy-balance residual, relative to the run's energy scale, above which a completed run
/// is reported as not resolving its motion: 1 % (a resolved run's residual is O(h²) and far
/// smaller: 1e-4 of the work on the test arm at m = 100).
pub const ENERGY_BALANCE_WARNING: f64 = 0.01;

/// The warning of a run whose energy balance E(T) − E(0) − W_joints + W_damping + W_hub is off
/// by more than [`ENERGY_BALANCE_WARNING`] of the scale max(|E(0)|, |E(T)|, |W_joints|,
/// W_damping, |W_hub|): the step does not resolve the motion (generalized-α is stable, not
/// accurate, at large h·ω, and on fast rotations it can find spurious roots).
pub fn energy_balance_warning(o: &Outcome) -> Option<String> {
    let (a, b) = (o.rows.first()?, o.rows.last()?);
    let residual = b.energy - a.energy - o.work + o.dissipation + o.hub_work;
    let scale = [a.energy, b.energy, o.work, o.dissipation, o.hub_work]
        .into_iter()
        .map(f64::abs)
        .fold(0.0, f64::max);
    (scale > 0.0 && residual.is_finite() && residual.abs() > ENERGY_BALANCE_WARNING * scale).then(|| {
        format!(
            "the energy balance is off by {residual:.3e} J ({:.1} % of the run's energy scale {scale:.3e} J) at t = {} s: the step does not resolve the motion; refine it (solver.substeps or steps)",
            100.0 * residual.abs() / scale,
            crate::expr::Short(b.t)
        )
    })
}

/// The warnings of a controlled run's limits: steps accepted at the floor step above the
/// error tolerance, when the local error they admitted beyond it exceeds what the tolerance
/// allows over the whole run ([`Controller::budget`]; below that, the floor at most doubles the
/// run's error bound, as on the start transients of the paper's scenes).
pub fn control_warnings(c: &Controller) -> Vec<String> {
    let st = c.stats();
    let mut w = vec![];
    if st.below_tolerance.0 > 0 && st.beyond_tolerance > c.budget() {
        w.push(format!(
            "{} steps at the floor step {:.3e} s (0.25/ω_max; the first at t = {} s) were accepted with their error above solver.rtol = {}, admitting {:.3e} m of local error beyond the tolerance, more than the {:.3e} m it allows over the run: the highest modes ring unresolved there, damped by rho_inf (set solver.substeps to resolve them)",
            st.below_tolerance.0,
            c.floor_step(),
            crate::expr::Short(st.below_tolerance.1),
            crate::expr::Short(c.rtol()),
            st.beyond_tolerance,
            c.budget()
        ));
    }
    w
}

/// The warning of a controlled run whose largest step h_max leaves modes of the model
/// unresolved (h_max·ω_max > [`crate::integrate::MAX_H_OMEGA`], ω_max the highest free
/// frequency at the joint coordinates `q`) while a force jump at `jump` \[s\] excites them:
/// their displacements are within the tolerance, their rates are not resolved.
pub fn unresolved_modes_warning(
    model: &Model,
    stats: &ControlStats,
    jump: Option<f64>,
    q: [f64; 2],
) -> Option<String> {
    let t = jump?;
    if model.elements == 0 || stats.h_max <= 0.0 {
        return None;
    }
    let w = crate::integrate::highest_frequency(model, q);
    let resolved = crate::integrate::MAX_H_OMEGA / stats.h_max;
    (w > resolved).then(|| {
        format!(
            "the force jumps at t = {} s excite modes up to {w:.4e} rad/s, and steps of up to {:.3e} s resolve only those below {resolved:.4e} rad/s: their displacements are within solver.rtol, their rates (q̇) are not resolved and are damped numerically (rho_inf); set solver.substeps for steps that resolve them",
            crate::expr::Short(t),
            stats.h_max
        )
    })
}

/// Link 2's angular velocity \[rad/s\] from the joint rates `v`: the frame-2 angle is
/// φ = q1 (R joint 1) + q2 (R joint 2) ([`crate::kinematics`]), so φ̇ sums the revolute
/// joints' rates (0 for PP).
pub fn link2_rate(model: &Model, v: [f64; 2]) -> f64 {
    (0..2).filter(|&k| model.is_revolute(k)).map(|k| v[k]).sum()
}

/// Raises `max` = (|φ̇| \[rad/s\], t \[s\]), the largest link-2 rate of a run so far, to that of
/// the state `s` if it is larger.
pub(crate) fn raise_link2_rate(max: &mut (f64, f64), model: &Model, s: &State) {
    let rate = link2_rate(model, [s.v[0], s.v[1]]).abs();
    if rate > max.0 {
        *max = (rate, s.t);
    }
}

/// The model-validity warning of a run whose largest |φ̇| of link 2 ([`link2_rate`]) was
/// `max_rate` = (|φ̇| \[rad/s\], t \[s\]): without geometric stiffening the linear
/// floating-frame beam softens under rotation (k − m·φ̇², Kane, Ryan & Banerjee 1987) and is
/// not valid once link 2 turns faster than its first clamped frequency ω₁ (at the joint
/// coordinates `q`, the run's last). `None` when it does not apply (no elastic coordinates,
/// stiffening on) or the rate stayed below ω₁.
pub fn spin_softening_warning(model: &Model, max_rate: (f64, f64), q: [f64; 2]) -> Option<String> {
    if model.elements == 0 || max_rate.0 <= 0.0 || model.geometric_stiffening() {
        return None;
    }
    let w1 = *crate::modes::natural_frequencies(model, q[0], q[1])
        .ok()?
        .first()?;
    (max_rate.0 > w1).then(|| {
        format!(
            "link 2 turned at {:.4e} rad/s at t = {} s, above its first clamped frequency {w1:.4e} rad/s: without geometric stiffening the linear beam model is not valid there",
            max_rate.0,
            crate::expr::Short(max_rate.1)
        )
    })
}

/// The warning of a run whose least d2 `least_d2` \[m\] was negative: every node was clamped
/// there.
pub(super) fn drawn_back_warning(least_d2: f64) -> Option<String> {
    (least_d2 < 0.0).then(|| {
        format!(
            "d2 < 0: the tip was drawn back behind the hub (least d2 = {least_d2} m); every node was clamped there"
        )
    })
}
