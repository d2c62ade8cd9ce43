//! The summary of an inverse run (SPEC §4 "Summaries"): a struct, printed for people by its
//! `Display` (one item a line, 4 significant digits, units) and as one JSON object by serde
//! (`flexlink inverse --json`), whether the run completed or stopped.

use serde::Serialize;
use std::fmt;

/// The summary of an inverse run. The keys SPEC §4 names come first; all lengths in m, times
/// in s, forces in N (P joint) or N·m (R joint) as `force_units` says.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InverseSummary {
    /// The solver's name (`stable`, `horizon`, `bisection`).
    pub solver: &'static str,
    /// Grid steps written (rows after row 0).
    pub steps_written: usize,
    /// Grid steps of the run, m.
    pub steps_total: usize,
    /// max_i |χ(t_i) − χ^C(t_i)| over the written rows on \[0, T\] (the stable inverse's rows
    /// in the windows are reported apart) \[m\].
    pub max_tip_error: f64,
    /// RMS of the tip error over the written rows on \[0, T\] \[m\].
    pub rms_tip_error: f64,
    /// Steps whose accepted state misses δ < ε (the paper's algorithm; 0 for the horizon
    /// solver, which has no ε).
    pub failed_steps: usize,
    /// Forward integrations of one grid step (or of the whole horizon: a run counts its steps).
    pub forward_integrations: usize,
    /// Wall time of the solve and its self-check \[s\].
    pub wall_s: f64,
    /// The fixed substeps per grid step the forces were computed with: the value
    /// `flexlink simulate --substeps` needs to replay them as they ran; 0 where the steps were
    /// chosen by accuracy (the paper's algorithm by default: replay without `--substeps`).
    pub substeps: usize,
    /// The refined replay's tip difference \[m\]: the written forces integrated with twice the
    /// substeps against the rows (`crate::inverse::replay`); `null` where that replay failed.
    pub self_check: Option<f64>,
    /// The same refined replay's largest tip error on \[0, T\] \[m\], by which the answer is
    /// judged (SPEC §4, "Answers are finite and sane"); absent where that replay failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_tip_error_refined: Option<f64>,
    /// Why the run stopped early, or why its answer is refused (one line); absent when it
    /// completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    /// T_pre: the pre-actuation before t = 0 \[s\] (0 without).
    pub pre_actuation: f64,
    /// T_post: the post-actuation after t = T \[s\] (0 without).
    pub post_actuation: f64,
    /// The stable inverse: the zeros of the linearized tip output at the path's start, as
    /// \[re, im\] \[1/s\], sorted by real part.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeros: Option<Vec<[f64; 2]>>,
    /// max δ (eq. 21) over the rows \[m\].
    pub max_delta: f64,
    /// "N" or "N·m" for joint 1 and joint 2.
    pub force_units: [&'static str; 2],
    /// Per joint, max_i |f_k(t_i)| of the held forces.
    pub max_force: [f64; 2],
    /// Per joint, max_i |f^r_k(t_i)| of the rigid inverse dynamics.
    pub max_force_rigid: [f64; 2],
    /// Per joint, max_i |f_k − f^r_k|.
    pub max_force_difference: [f64; 2],
    /// The largest angular rate of link 2 over the run \[rad/s\] and when \[s\].
    pub max_link2_rate: [f64; 2],
    /// The whole-horizon solver's own figures (`--solver horizon`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub horizon: Option<HorizonSummary>,
    /// The stable inverse's own figures (`--solver stable`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stable: Option<StableSummary>,
}

/// What the stable inverse adds to the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StableSummary {
    /// Which method gave the answer: `newton` (the simultaneous multiple-shooting solve) or
    /// `levenberg-marquardt` (the single-shooting fallback).
    pub method: &'static str,
    /// Why the iteration stopped (`converged`, `iteration cap`, …).
    pub stop: &'static str,
    /// Iterations (linearizations), both methods.
    pub iterations: usize,
    /// Forward runs of the whole grid (shooting passes count as one; the last is the
    /// self-check).
    pub runs: usize,
    /// The cost at the rigid forces and at the end \[m²\].
    pub cost: [f64; 2],
    /// The solve's cost in replays: its wall time over that of one replay of its own forces
    /// at its substeps, measured in the same run.
    pub replays: f64,
    /// How T_pre and T_post were sized (`decay`, `scene`, `no-zero`, `capped`).
    pub windows: [crate::inverse::stable::Sizing; 2],
    /// T_pre and T_post as sized (from the zeros, or the scene, or cut where the path
    /// continued leaves the workspace), before rounding to whole grid steps \[s\].
    pub windows_from_zeros: [f64; 2],
    /// The smallest and the largest unstable zero rate along the path \[1/s\]; `null` without.
    pub unstable_rates: Option<[f64; 2]>,
    /// max tip error against the path continued, in the windows (t < 0, t > T) \[m\].
    pub max_tip_error_windows: f64,
    /// max |w_tip| over all rows \[m\].
    pub max_w_tip: f64,
}

/// What the whole-horizon solver adds to the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HorizonSummary {
    /// Why the iteration stopped (`converged`, `iteration cap`, …).
    pub stop: &'static str,
    /// Levenberg–Marquardt iterations in all, both phases.
    pub iterations: usize,
    /// Of those, the coarse phase's.
    pub coarse_iterations: usize,
    /// The coarse phase's substeps per grid step.
    pub coarse_substeps: usize,
    /// Forward runs of the whole horizon (the last is the self-check).
    pub runs: usize,
    /// The final phase's cost at its start and at its end \[m²\].
    pub cost: [f64; 2],
    /// max tip error over t ≥ 0.5 s \[m\].
    pub max_tip_error_after_half_second: f64,
    /// max |w_tip| over the rows \[m\].
    pub max_w_tip: f64,
    /// With a coarse phase: its final cost at its own substeps and the cost of the same forces
    /// at the solver's \[m²\].
    pub coarse_transfer: Option<[f64; 2]>,
    /// Pre-actuation steps written by `--pre` (t ≤ 0).
    pub pre_steps: usize,
    /// Per joint, the largest pre-actuation force \[N or N·m\].
    pub pre_max_force: [f64; 2],
}

/// `x` with 4 significant digits as it reads best: a plain decimal for 1e-3 ≤ |x| < 1e5
/// (`2.35`, `19.01`, `0.008694`, trailing zeros dropped), else exponent form (`1.235e5`);
/// `0`; `failed` for NaN. `--json` keeps full precision.
pub fn sig4(x: f64) -> String {
    if x.is_nan() {
        return "failed".into();
    }
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let rounded: f64 = format!("{x:.3e}").parse().unwrap_or(x);
    if !(1e-3..1e5).contains(&rounded.abs()) {
        return format!("{x:.3e}");
    }
    let digits = (3 - rounded.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{rounded:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// A length `x` \[m\] with 4 significant digits and the SI prefix it reads best in (`9.828 µm`,
/// `2.96 mm`, `0.4836 m`): the prefix that puts |x| in [1, 1000) below 1 m, metres above;
/// `0 m`; `failed` for NaN.
pub fn length(x: f64) -> String {
    let a = x.abs();
    let (scale, unit) = if !a.is_finite() || a == 0.0 || a >= 1e-1 {
        (1.0, "m")
    } else if a >= 1e-3 {
        (1e3, "mm")
    } else if a >= 1e-6 {
        (1e6, "µm")
    } else {
        (1e9, "nm")
    };
    match sig4(x * scale).as_str() {
        "failed" => "failed".into(),
        v => format!("{v} {unit}"),
    }
}

impl fmt::Display for InverseSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "solver: {}", self.solver)?;
        writeln!(
            f,
            "steps written: {} of {}",
            self.steps_written, self.steps_total
        )?;
        if let Some(why) = &self.stopped {
            writeln!(f, "stopped: {why}")?;
        }
        writeln!(f, "max tip error: {}", length(self.max_tip_error))?;
        writeln!(f, "rms tip error: {}", length(self.rms_tip_error))?;
        writeln!(f, "max delta: {}", length(self.max_delta))?;
        writeln!(f, "failed steps: {}", self.failed_steps)?;
        writeln!(f, "forward integrations: {}", self.forward_integrations)?;
        self.write_steps(f)?;
        self.write_windows(f)?;
        self.write_forces(f)?;
        if let Some(h) = &self.horizon {
            h.write(f, self.substeps, self.force_units)?;
        }
        if let Some(st) = &self.stable {
            st.write(f)?;
        }
        write!(f, "wall time: {} s", sig4(self.wall_s))
    }
}

impl InverseSummary {
    /// The substeps (or the steps chosen by accuracy) and the self-check at them.
    fn write_steps(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.substeps == 0 {
            writeln!(f, "steps: chosen by accuracy (solver.rtol)")?;
        } else {
            writeln!(f, "substeps: {} per grid step", self.substeps)?;
        }
        writeln!(
            f,
            "self-check (replay at {}): {}",
            if self.substeps == 0 {
                "rtol/4, the steps halved"
            } else {
                "twice the substeps"
            },
            length(self.self_check.unwrap_or(f64::NAN))
        )?;
        if let Some(e) = self.max_tip_error_refined {
            writeln!(f, "max tip error of the refined replay: {}", length(e))?;
        }
        Ok(())
    }

    /// T_pre and T_post where there are any, and the zeros (the stable inverse).
    fn write_windows(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.pre_actuation > 0.0 {
            writeln!(f, "pre-actuation: {} s", sig4(self.pre_actuation))?;
        }
        if self.post_actuation > 0.0 {
            writeln!(f, "post-actuation: {} s", sig4(self.post_actuation))?;
        }
        if let Some(z) = &self.zeros {
            let unstable = z.iter().filter(|z| z[0] > 0.0).count();
            let slowest = z
                .iter()
                .filter(|z| z[0] > 0.0)
                .map(|z| z[0])
                .fold(f64::INFINITY, f64::min);
            write!(f, "zeros at t = 0: {} ({unstable} unstable", z.len())?;
            if unstable > 0 {
                write!(f, ", slowest Re {} 1/s", sig4(slowest))?;
            }
            writeln!(f, ")")?;
        }
        Ok(())
    }

    /// The joint forces against the rigid robot's, and link 2's largest rate.
    fn write_forces(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let u = self.force_units;
        for k in 0..2 {
            writeln!(
                f,
                "max |f{j}|: {} {} (rigid {})",
                sig4(self.max_force[k]),
                u[k],
                sig4(self.max_force_rigid[k]),
                j = k + 1
            )?;
        }
        for k in 0..2 {
            writeln!(
                f,
                "max |f{j} - f{j}_rigid|: {} {}",
                sig4(self.max_force_difference[k]),
                u[k],
                j = k + 1
            )?;
        }
        writeln!(
            f,
            "max link 2 rate: {} rad/s at t = {} s",
            sig4(self.max_link2_rate[0]),
            sig4(self.max_link2_rate[1])
        )
    }
}

impl HorizonSummary {
    /// Its lines of the summary's text; `substeps` are the solver's, `u` the force units.
    fn write(&self, f: &mut fmt::Formatter<'_>, substeps: usize, u: [&str; 2]) -> fmt::Result {
        let h = self;
        writeln!(f, "horizon stop: {}", h.stop)?;
        writeln!(
            f,
            "horizon iterations: {} ({} in the coarse phase at {} substeps), {} runs",
            h.iterations, h.coarse_iterations, h.coarse_substeps, h.runs
        )?;
        writeln!(
            f,
            "horizon cost: {} -> {} m^2",
            sig4(h.cost[0]),
            sig4(h.cost[1])
        )?;
        if let Some([c, at]) = h.coarse_transfer {
            writeln!(
                f,
                "coarse phase cost: {} m^2 at {} substeps, {} m^2 at {}",
                sig4(c),
                h.coarse_substeps,
                sig4(at),
                substeps
            )?;
        }
        writeln!(
            f,
            "max tip error after 0.5 s: {}",
            length(h.max_tip_error_after_half_second)
        )?;
        writeln!(f, "max |w_tip|: {}", length(h.max_w_tip))?;
        if h.pre_steps > 0 {
            writeln!(
                f,
                "pre-actuation forces: {} steps, max |f1| {} {}, max |f2| {} {}",
                h.pre_steps,
                sig4(h.pre_max_force[0]),
                u[0],
                sig4(h.pre_max_force[1]),
                u[1]
            )?;
        }
        Ok(())
    }
}

impl StableSummary {
    /// Its lines of the summary's text.
    fn write(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let st = self;
        writeln!(f, "stable stop: {}", st.stop)?;
        writeln!(
            f,
            "stable iterations: {}, {} runs, cost {} -> {} m^2",
            st.iterations,
            st.runs,
            sig4(st.cost[0]),
            sig4(st.cost[1])
        )?;
        writeln!(f, "solve cost: {} replays of its forces", sig4(st.replays))?;
        let name = |k: usize| {
            serde_json::to_value(st.windows[k])
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        };
        writeln!(
            f,
            "windows: T_pre {} ({}), T_post {} ({}) s from the zeros",
            sig4(st.windows_from_zeros[0]),
            name(0),
            sig4(st.windows_from_zeros[1]),
            name(1)
        )?;
        writeln!(
            f,
            "max tip error in the windows: {}",
            length(st.max_tip_error_windows)
        )?;
        writeln!(f, "max |w_tip|: {}", length(st.max_w_tip))
    }
}
