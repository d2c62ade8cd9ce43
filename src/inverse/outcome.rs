//! What an inverse run returns: its rows (SPEC §4), the summary's figures over them and why
//! it stopped.

use super::error::InverseError;

/// One row of `flexlink inverse` (SPEC §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseRow {
    /// t_i \[s\].
    pub t: f64,
    /// Flexible joint coordinates reached at t_i.
    pub q: [f64; 2],
    /// Rigid IK at t_i.
    pub q_rigid: [f64; 2],
    /// Forces held over (t_{i−1}, t_i] (row 0: the rigid force at t = 0).
    pub f: [f64; 2],
    /// Rigid forces at t_i.
    pub f_rigid: [f64; 2],
    /// Tip χ^C(t_i) \[m\].
    pub tip: [f64; 2],
    /// Tip flexural displacement u_{2n+1} \[m\].
    pub w_tip: f64,
    /// Tip slope u_{2n+2} \[rad\].
    pub slope_tip: f64,
    /// δ of eq. 21 \[m\].
    pub delta: f64,
    /// |χ(t_i) − χ^C(t_i)| \[m\].
    pub tip_error: f64,
    /// Bisection iterations.
    pub iterations: usize,
    /// Forward integrations spent on this step.
    pub integrations: usize,
}

/// Whether time `t` \[s\] lies on the path's \[0, T\] (`duration` T, to 1e-12 of it, the
/// rounding of a grid time), rather than in the stable inverse's windows before 0 or after T.
pub fn on_path(t: f64, duration: f64) -> bool {
    t >= 0.0 && t <= duration * (1.0 + 1e-12)
}

/// Per-joint force maxima of an inverse run ([`InverseOutcome::force_maxima`]) \[N for a P joint,
/// N·m for an R joint\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceMaxima {
    /// max_i |F_k(t_i)|, the forces held.
    pub held: [f64; 2],
    /// max_i |F^r_k(t_i)|, the rigid inverse dynamics.
    pub rigid: [f64; 2],
    /// max_i |F_k(t_i) − F^r_k(t_i)|.
    pub difference: [f64; 2],
}

/// The outcome of an inverse run: its rows up to where it stopped, and the summary.
#[derive(Clone, Debug)]
pub struct InverseOutcome {
    /// Rows t_0 … (SPEC §4).
    pub rows: Vec<InverseRow>,
    /// Steps whose accepted (replayed) state misses δ < ε: the bisection hit its cap, or the
    /// replay of its force landed elsewhere ([`super::bisection::solve`]).
    pub failed_steps: usize,
    /// Forward integrations in all.
    pub forward_integrations: usize,
    /// Why it stopped early, if it did.
    pub failure: Option<InverseError>,
    /// The largest angular rate of link 2 over the run's states, (|φ̇| \[rad/s\], t \[s\])
    /// ([`crate::simulate::link2_rate`]; for the model-validity warning
    /// [`crate::simulate::spin_softening_warning`]): at the grid points for the paper's
    /// algorithm, at every substep (pre-actuation included) for the whole-horizon solver.
    pub max_link2_rate: (f64, f64),
    /// The step control's limits the run reached (one line each, with times): steps accepted
    /// at the minimum step above the tolerance ([`crate::simulate::control_warnings`]).
    pub warnings: Vec<String>,
}

impl InverseOutcome {
    /// An outcome with no rows, nothing counted and no failure (a run's start).
    pub(crate) fn empty() -> InverseOutcome {
        InverseOutcome {
            rows: vec![],
            failed_steps: 0,
            forward_integrations: 0,
            failure: None,
            max_link2_rate: (0.0, 0.0),
            warnings: vec![],
        }
    }
    /// Raises [`InverseOutcome::max_link2_rate`] to the rate of `s` if it is larger.
    pub(crate) fn note_rate(&mut self, model: &crate::model::Model, s: &crate::integrate::State) {
        crate::simulate::raise_link2_rate(&mut self.max_link2_rate, model, s);
    }
    /// max δ over the rows \[m\].
    pub fn max_delta(&self) -> f64 {
        self.rows.iter().map(|r| r.delta).fold(0.0, f64::max)
    }
    /// Per joint, over the rows: the largest held force, the largest rigid force and the largest
    /// difference between them — the flexible arm's joint forces against the rigid robot's
    /// along the same path, and their difference (paper figs. 5–7) \[N or N·m\].
    pub fn force_maxima(&self) -> ForceMaxima {
        let mut m = ForceMaxima::default();
        for r in &self.rows {
            for k in 0..2 {
                m.held[k] = m.held[k].max(r.f[k].abs());
                m.rigid[k] = m.rigid[k].max(r.f_rigid[k].abs());
                m.difference[k] = m.difference[k].max((r.f[k] - r.f_rigid[k]).abs());
            }
        }
        m
    }
    /// (max, RMS) of |Δχ| over the rows on the path's \[0, T\] (`duration` T): the stable
    /// inverse's windows left out \[m\].
    pub fn tip_errors_on_path(&self, duration: f64) -> (f64, f64) {
        let on: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| on_path(r.t, duration))
            .map(|r| r.tip_error)
            .collect();
        let n = on.len().max(1) as f64;
        let max = on.iter().copied().fold(0.0, f64::max);
        (
            max,
            (on.iter().map(|e| e * e).sum::<f64>() / n + 0.0).sqrt(),
        )
    }
    /// max |Δχ| \[m\].
    pub fn max_tip_error(&self) -> f64 {
        self.rows.iter().map(|r| r.tip_error).fold(0.0, f64::max)
    }
    /// RMS |Δχ| \[m\].
    pub fn rms_tip_error(&self) -> f64 {
        let n = self.rows.len().max(1) as f64;
        (self
            .rows
            .iter()
            .map(|r| r.tip_error * r.tip_error)
            .sum::<f64>()
            / n
            + 0.0) // an empty sum is −0.0
            .sqrt()
    }
}
