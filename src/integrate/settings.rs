//! `solver.integrator`, `substeps`, `rho_inf`, `rtol`, `atol` (SPEC §3): how a forward run
//! integrates, with the defaults and the checks a setting must pass.

use crate::validate::{Invalid, require};

/// The forward integrators a scene may name in `solver.integrator`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// `"generalized-alpha"` (default): implicit, second order, numerical damping ρ∞
    /// (`crate::integrate::generalized_alpha`).
    GeneralizedAlpha,
    /// `"dopri5"`: explicit Dormand–Prince 5(4) with step control (`crate::integrate::explicit`).
    Dopri5,
}

impl Integrator {
    /// Every integrator with its name in `solver.integrator`.
    pub const NAMED: &'static [(&'static str, Integrator)] = &[
        ("generalized-alpha", Integrator::GeneralizedAlpha),
        ("dopri5", Integrator::Dopri5),
    ];
    /// Its name in `solver.integrator`.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::GeneralizedAlpha => "generalized-alpha",
            Integrator::Dopri5 => "dopri5",
        }
    }
}

/// `solver.integrator`, `substeps`, `rho_inf`, `rtol`, `atol`: how a forward run integrates.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Integration {
    /// The integrator; default generalized-α.
    pub method: Integrator,
    /// Integrator substeps per time step, 1 ≤ substeps ≤ 10⁵ (fixed steps); absent: the
    /// implicit integrator's steps are chosen by accuracy (`crate::integrate::control`, at
    /// [`Integration::rtol`]), the explicit one uses 1 (its own step control runs inside).
    pub substeps: Option<usize>,
    /// ρ∞: spectral radius at infinite frequency of the generalized-α integrator, in \[0, 1\];
    /// default 0.9
    pub rho_inf: f64,
    /// `solver.rtol`, > 0: the accuracy the steps aim at — for generalized-α the local error
    /// tolerance of its step control relative to the running elastic-deflection scale
    /// (`crate::integrate::control`), for `dopri5` its relative tolerance; absent: each
    /// method's default ([`Integration::controlled_rtol`], [`Integration::explicit_rtol`])
    pub rtol: Option<f64>,
    /// Absolute tolerance of the explicit integrator, > 0; default 1e-12
    pub atol: f64,
}

impl Integration {
    /// The default `solver.rtol` of generalized-α's step control (docs/decisions.md): the
    /// tolerance that makes each scene's default forward run accurate to about 1 % of its peak
    /// tip deflection against an rtol-1e-10 explicit reference: 1e-3 per second of run
    /// (`crate::integrate::control::UNIT_TIME`), docs/integration-step.md.
    pub const DEFAULT_RTOL: f64 = 1e-3;
    /// The default `solver.rtol` of the explicit integrator: 1e-10 (a reference solution).
    pub const DEFAULT_EXPLICIT_RTOL: f64 = 1e-10;

    /// `solver.rtol` for generalized-α's step control, else [`Integration::DEFAULT_RTOL`].
    pub fn controlled_rtol(&self) -> f64 {
        self.rtol.unwrap_or(Integration::DEFAULT_RTOL)
    }

    /// `solver.rtol` for the explicit integrator, else [`Integration::DEFAULT_EXPLICIT_RTOL`].
    pub fn explicit_rtol(&self) -> f64 {
        self.rtol.unwrap_or(Integration::DEFAULT_EXPLICIT_RTOL)
    }
}

impl Default for Integration {
    /// Generalized-α with ρ∞ = [`Integration::DEFAULT_RHO_INF`], steps chosen by accuracy at
    /// [`Integration::DEFAULT_RTOL`], the explicit method's atol 1e-12.
    fn default() -> Integration {
        Integration {
            method: Integrator::GeneralizedAlpha,
            substeps: None,
            rho_inf: Integration::DEFAULT_RHO_INF,
            rtol: None,
            atol: Integration::DEFAULT_ATOL,
        }
    }
}

impl Integration {
    /// Default ρ∞ of generalized-α: 0.9 (mild numerical damping of the unresolved modes).
    pub const DEFAULT_RHO_INF: f64 = 0.9;
    /// Default absolute tolerance of the explicit integrator.
    pub const DEFAULT_ATOL: f64 = 1e-12;
    /// The largest `solver.substeps`.
    pub const MAX_SUBSTEPS: usize = 100_000;

    /// Checks every field against the range its key allows.
    ///
    /// # Errors
    /// [`Invalid`] naming the first key out of range.
    pub fn validate(&self) -> Result<(), Invalid> {
        if let Some(k) = self.substeps {
            require(
                (1..=Integration::MAX_SUBSTEPS).contains(&k),
                "solver.substeps",
                "an integer in [1, 100000]",
            )?;
        }
        require(
            (0.0..=1.0).contains(&self.rho_inf),
            "solver.rho_inf",
            "in [0, 1]",
        )?;
        if let Some(r) = self.rtol {
            require(r > 0.0 && r < 1.0, "solver.rtol", "in (0, 1)")?;
        }
        require(
            self.atol > 0.0 && self.atol.is_finite(),
            "solver.atol",
            "> 0",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_key_is_named() {
        assert_eq!(Integration::default().validate(), Ok(()));
        let bad = |f: fn(&mut Integration)| {
            let mut s = Integration::default();
            f(&mut s);
            s.validate().unwrap_err().key
        };
        assert_eq!(bad(|s| s.substeps = Some(0)), "solver.substeps");
        assert_eq!(bad(|s| s.rho_inf = 1.5), "solver.rho_inf");
        assert_eq!(bad(|s| s.rho_inf = f64::NAN), "solver.rho_inf");
        assert_eq!(bad(|s| s.rtol = Some(1.0)), "solver.rtol");
        assert_eq!(bad(|s| s.atol = 0.0), "solver.atol");
    }
}
