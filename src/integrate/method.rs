//! Which stepper a scene asks for, and a boxed stepper of it.

use super::explicit;
use super::generalized_alpha;
use super::stepper::Stepper;

/// Which stepper a scene asks for (`solver.integrator`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Generalized-α with spectral radius ρ∞ at infinite frequency.
    GeneralizedAlpha {
        /// ρ∞ in \[0, 1\].
        rho_inf: f64,
    },
    /// An explicit Dormand–Prince pair with relative and absolute tolerances.
    Explicit {
        /// Which pair.
        pair: explicit::Pair,
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Method {
    /// The method a scene's `[solver]` names (default generalized-α with its ρ∞).
    pub fn from_settings(s: &super::settings::Integration) -> Method {
        match s.method {
            super::settings::Integrator::Dopri5 => Method::Explicit {
                pair: explicit::Pair::Dopri5,
                rtol: s.explicit_rtol(),
                atol: s.atol,
            },
            super::settings::Integrator::GeneralizedAlpha => {
                Method::GeneralizedAlpha { rho_inf: s.rho_inf }
            }
        }
    }

    /// A boxed stepper of this method.
    pub fn stepper(self) -> Box<dyn Stepper> {
        match self {
            Method::GeneralizedAlpha { rho_inf } => {
                Box::new(generalized_alpha::GeneralizedAlpha::new(rho_inf))
            }
            Method::Explicit { pair, rtol, atol } => {
                Box::new(explicit::Explicit::new(pair, rtol, atol))
            }
        }
    }
}
