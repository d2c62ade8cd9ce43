//! The error a setting's `validate()` returns: the dotted scene key and the requirement it
//! fails, in one line (russell's `Params::validate`, one per method).

/// A setting outside the range its key allows.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("key `{key}`: must be {requirement}")]
pub struct Invalid {
    /// The dotted scene key, e.g. `solver.rho_inf`.
    pub key: &'static str,
    /// What the value must be, e.g. `in [0, 1]`.
    pub requirement: &'static str,
}

/// `Ok` when `holds`, else [`Invalid`] for `key` with its `requirement`.
///
/// # Errors
/// [`Invalid`] when the requirement does not hold (NaN never satisfies a range).
pub fn require(holds: bool, key: &'static str, requirement: &'static str) -> Result<(), Invalid> {
    if holds {
        Ok(())
    } else {
        Err(Invalid { key, requirement })
    }
}
