//! The choices a caller names at the edge — the CLI's `--solver` and `--interp`, the Python
//! package's `solver=` and `interp=` — as enums, each with its names and the one parse both
//! edges share ([`InverseSolver::from_name`], [`Interp::from_name`]).

/// The inverse solvers a run can use: one entry per solver, so a further solver is one more
/// variant here, one more arm in [`super::setup::inverse`] and one more function in
/// `run/inverse.rs` (dispatched by [`super::command::inverse`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum InverseSolver {
    /// The paper's step-by-step bisection algorithm ([`crate::inverse::bisection`]).
    Bisection,
    /// The whole-horizon least-squares inverse from the fixed start
    /// ([`crate::inverse::horizon`]); `epsilon` does not apply.
    Horizon,
    /// The stable inverse with pre- and post-actuation ([`crate::inverse::stable`]): the
    /// default of `flexlink inverse` (SPEC §2), the one that tracks the tip exactly on the
    /// paper's scenes; `epsilon` does not apply.
    #[default]
    Stable,
}

impl InverseSolver {
    /// Every inverse solver, in report order.
    pub const ALL: &'static [InverseSolver] = &[
        InverseSolver::Bisection,
        InverseSolver::Horizon,
        InverseSolver::Stable,
    ];

    /// Its name on the command line and in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            InverseSolver::Bisection => "bisection",
            InverseSolver::Horizon => "horizon",
            InverseSolver::Stable => "stable",
        }
    }

    /// The solver of that name.
    pub fn from_name(name: &str) -> Option<InverseSolver> {
        InverseSolver::ALL
            .iter()
            .copied()
            .find(|s| s.name() == name)
    }
}

/// How a forces table is read between its rows (`simulate --interp`; SPEC §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Interp {
    /// Row i held over (t_{i−1}, t_i] (zero-order hold), the default: what `inverse` writes.
    #[default]
    Hold,
    /// Linear interpolation between the rows.
    Linear,
}

impl Interp {
    /// Both, in the order the CLI lists them.
    pub const ALL: &'static [Interp] = &[Interp::Hold, Interp::Linear];

    /// Its name on the command line and in the Python package.
    pub fn name(self) -> &'static str {
        match self {
            Interp::Hold => "hold",
            Interp::Linear => "linear",
        }
    }

    /// The reading of that name.
    pub fn from_name(name: &str) -> Option<Interp> {
        Interp::ALL.iter().copied().find(|i| i.name() == name)
    }

    /// Whether the table is interpolated linearly (the `linear` flag of
    /// [`crate::simulate::forces::ForceInput::from_csv`]).
    pub fn is_linear(self) -> bool {
        self == Interp::Linear
    }
}
