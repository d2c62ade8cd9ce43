//! The stable inverse's windows ([`super`], "Windows"): T_pre and T_post sized from the zeros
//! of the tip output along the path ([`crate::inverse::zeros`]), or set by the scene, and cut
//! where the path continued leaves the workspace.

use super::settings::Settings;
use crate::inverse::error::InverseError;
use crate::inverse::zeros::{self, path_zeros, slowest_rates};
use crate::model::Model;
use crate::robot::Branch;
use crate::trajectory::Trajectory;
use nalgebra::Complex;

/// The zeros are sampled every this many grid steps of the path while the windows are sized: 5.
pub const ZERO_SAMPLING: usize = 5;
/// The quantile of the sampled slowest rates that sets a window's rate: 0.25, the lower
/// quartile ([`windows`]).
pub const WINDOW_QUANTILE: f64 = 0.25;

/// How a window was sized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sizing {
    /// Set by the scene.
    Scene,
    /// No zero on that side (unstable for T_pre, decaying stable for T_post) along the path:
    /// no window.
    NoZero,
    /// The slowest zero's mode decays to [`zeros::WINDOW_DECAY`] across it.
    Decay,
    /// Bounded by [`zeros::MAX_WINDOW_FACTOR`]·T.
    Capped,
    /// Cut where the path continued leaves the workspace (or link 2 leaves its hub).
    Truncated,
}

/// The windows and the zeros they come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Windows {
    /// The zeros at the path's start t = 0 (sorted by real part) \[1/s\].
    pub zeros: Vec<Complex<f64>>,
    /// T_pre \[s\] (before rounding up to whole grid steps).
    pub pre: f64,
    /// T_post \[s\].
    pub post: f64,
    /// How each was sized.
    pub sizing: [Sizing; 2],
    /// The smallest and the largest unstable rate σ seen along the path \[1/s\] (`None`: no
    /// unstable zero): the first sizes T_pre, the second is how fast the causal inverse
    /// diverges.
    pub unstable_rates: Option<(f64, f64)>,
}

/// Sizes the windows from the zeros along the path (module docs of [`crate::inverse::zeros`]).
///
/// At the samples t = 0, 5Δt, 10Δt, … T of the path ([`ZERO_SAMPLING`]), the slowest
/// non-marginal unstable rate σ_u(t) and stable rate σ_s(t) of the frozen-time zeros; the
/// window's rate σ* is their lower quartile ([`WINDOW_QUANTILE`]) over the samples that have
/// one, and the window ln(1/[`zeros::WINDOW_DECAY`])/σ*, bounded by [`zeros::MAX_WINDOW_FACTOR`]·T:
/// the time over which the slow zero mode of a quarter of the path decays to 1e-3. Not the
/// minimum: frozen-time zeros of the time-varying arm are indicative only, and at single poses
/// a zero pair nears the imaginary axis (C_PR at t = 0; undamped it is marginal there and
/// drops out), which would set an unbounded window or, left out, a far too short one
/// (measured in docs/stable.md, "Windows"). No such zero at any sample: no window.
pub fn windows(
    model: &Model,
    trajectory: &Trajectory,
    branch: Branch,
    duration: f64,
    steps: usize,
) -> Result<Windows, InverseError> {
    // The zeros at t = 0, the first sample (its error is the windows' error).
    let start = path_zeros(model, trajectory, branch, 0.0)?;
    let samples = steps.div_ceil(ZERO_SAMPLING).max(1);
    let mut rates: [Vec<f64>; 2] = [vec![], vec![]];
    let mut range: Option<(f64, f64)> = None;
    for i in 0..=samples {
        let t = (duration * (i * ZERO_SAMPLING) as f64 / steps.max(1) as f64).min(duration);
        let sampled = if i == 0 {
            Ok(start.clone())
        } else {
            path_zeros(model, trajectory, branch, t)
        };
        let Ok(z) = sampled else {
            continue;
        };
        let (u, s) = slowest_rates(&z);
        rates[0].extend(u);
        rates[1].extend(s);
        let fastest = z
            .iter()
            .filter(|z| z.re > 0.0 && !zeros::is_marginal(**z))
            .map(|z| z.re)
            .fold(None, |a: Option<f64>, r| Some(a.map_or(r, |a| a.max(r))));
        if let (Some(lo), Some(hi)) = (u, fastest) {
            range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    let size = |mut r: Vec<f64>| -> (f64, Sizing) {
        if r.is_empty() {
            return (0.0, Sizing::NoZero);
        }
        r.sort_by(f64::total_cmp);
        let q = r[((r.len() - 1) as f64 * WINDOW_QUANTILE).round() as usize];
        let w = zeros::window(Some(q), duration);
        if w >= zeros::MAX_WINDOW_FACTOR * duration {
            (w, Sizing::Capped)
        } else {
            (w, Sizing::Decay)
        }
    };
    let [ru, rs] = rates;
    let (pre, s0) = size(ru);
    let (post, s1) = size(rs);
    Ok(Windows {
        zeros: start,
        pre,
        post,
        sizing: [s0, s1],
        unstable_rates: range,
    })
}

/// How many of the `n` grid steps of a window (`side` 0: before 0, 1: after T) the path
/// continued can be followed: the rigid IK of χ, χ̇, χ̈ succeeds at each step's end, and a P
/// joint 2 keeps 0 ≤ d2 ≤ L2.
fn reachable_steps(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    side: usize,
    n: usize,
) -> usize {
    let dt = crate::time_grid::TimeGrid::new(settings.duration, settings.steps).dt();
    let l2 = model.geometry.l2;
    (1..=n)
        .take_while(|&k| {
            let t = if side == 0 {
                -(k as f64) * dt
            } else {
                settings.duration + k as f64 * dt
            };
            crate::rigid::joint_state(
                &model.geometry,
                settings.branch,
                t,
                trajectory.derivatives(t).into(),
            )
            .is_ok_and(|st| model.is_revolute(1) || (0.0..=l2).contains(&st.q[1]))
        })
        .count()
}

/// The windows of a solve with `settings`: from the zeros ([`windows`]) unless the scene sets
/// them, and a window from the zeros cut where the path continued can no longer be followed
/// (a scene's own window is kept, and its rigid IK error reported by the solve).
pub(crate) fn fitted(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
) -> Result<Windows, InverseError> {
    let mut w = windows(
        model,
        trajectory,
        settings.branch,
        settings.duration,
        settings.steps,
    )?;
    if let Some(p) = settings.pre_actuation {
        w.pre = p;
        w.sizing[0] = Sizing::Scene;
    }
    if let Some(p) = settings.post_actuation {
        w.post = p;
        w.sizing[1] = Sizing::Scene;
    }
    let dt = crate::time_grid::TimeGrid::new(settings.duration, settings.steps).dt();
    for side in 0..2 {
        if w.sizing[side] == Sizing::Scene {
            continue;
        }
        let want = if side == 0 { w.pre } else { w.post };
        let n = ((want / dt) * (1.0 - 1e-12)).ceil().max(0.0) as usize;
        let ok = reachable_steps(model, trajectory, settings, side, n);
        if ok < n {
            let cut = ok as f64 * dt;
            if side == 0 {
                w.pre = cut;
            } else {
                w.post = cut;
            }
            w.sizing[side] = Sizing::Truncated;
        }
    }
    Ok(w)
}
