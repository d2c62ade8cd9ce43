//! The command line's grammar (SPEC §4): every command with its arguments, as `clap` parses
//! them. The binary (`src/main.rs`) matches on [`Command`] and calls [`crate::run::command`].
//! The choices (`--solver`, `--interp`) parse straight into the library's enums
//! ([`InverseSolver`], [`Interp`]) by their [`ValueEnum`] below, spelled by their `name`.
//! Built with the `cli` feature.

use crate::run::{Interp, InverseSolver};
use clap::builder::PossibleValue;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// `flexlink`'s arguments.
#[derive(Parser)]
#[command(
    name = "flexlink",
    version,
    about = "Dynamics of two-link planar flexible robots (My & Bien 2020)"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// A real number on the command line that must be finite.
pub fn finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// The commands, each with its arguments (documented for `--help`).
#[allow(missing_docs)]
#[derive(Subcommand)]
pub enum Command {
    /// Print the resolved model: coordinates, included and left-out terms.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print M, K, D, C·Q̇, the tip and the active set at a state, as JSON.
    Matrices {
        /// The scene file (TOML).
        scene: PathBuf,
        /// STATE.json: {"q": \[2n+4 values\], "qd": \[2n+4 values\]}.
        #[arg(long)]
        state: PathBuf,
    },
    /// Natural frequencies of link 2 with the joints locked, as JSON.
    Modes {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Locked q1 \[m or rad\] (default: the start of the forward run).
        #[arg(long, allow_negative_numbers = true, value_parser = finite)]
        q1: Option<f64>,
        /// Locked q2 \[m or rad\] (default: the start of the forward run).
        #[arg(long, allow_negative_numbers = true, value_parser = finite)]
        q2: Option<f64>,
    },
    /// Forward dynamics on the solver grid, as CSV.
    Simulate {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Joint forces: CSV with columns t,f1,f2 (more allowed) covering the run; overrides
        /// the scene's drive.
        #[arg(long)]
        forces: Option<PathBuf>,
        /// How to read --forces between rows: `hold` (row i over (t_{i-1}, t_i], default) or `linear`.
        #[arg(long, value_enum, default_value_t = Interp::Hold)]
        interp: Interp,
        /// Integrator substeps per grid step, overriding the scene's `solver.substeps` and the
        /// automatic choice (replay an inverse output with the substeps its summary names).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        substeps: Option<u64>,
        /// Output CSV (default: stdout).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
    },
    /// Inverse dynamics: joint forces that make the flexible tip follow the trajectory, as CSV.
    Inverse {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output CSV (default: stdout; the summary then goes to stderr).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Write the paper's figures 4–9 for this scene (SVG) into DIR.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// The inverse solver: `stable` (exact tip tracking with pre- and post-actuation,
        /// default), `horizon` (fixed-start least squares) or `bisection` (the paper's).
        #[arg(long, value_enum, default_value_t = InverseSolver::Stable)]
        solver: InverseSolver,
        /// `--solver horizon` with `solver.pre_actuation`: write the pre-actuation forces
        /// (t,f1,f2; row j held over (t_j − Δt, t_j], t ≤ 0) to this CSV (the stable inverse
        /// writes its windows in the rows themselves).
        #[arg(long)]
        pre: Option<PathBuf>,
        /// Print the summary as one JSON object (SPEC §4 keys) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Every printed formula of the paper (eqs. 11–15) against the AD-derived element matrix.
    PaperCheck {
        /// Print JSON (a list of entries) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Error against run time: one row per solver setting, as CSV (SPEC §4), and a log–log plot.
    Sweep {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Write the log–log plot (error against wall time, SVG) to FILE.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Run only the K-th of N parts of the setting list (1 <= K <= N), e.g. for a job array.
        #[arg(long)]
        shard: Option<String>,
    },
    /// Join sweep CSVs (shards) into OUT.csv, sorted by setting; headers must match.
    Merge {
        /// The merged CSV to write.
        #[arg(short = 'o', long = "output", required = true)]
        output: PathBuf,
        /// The shard CSVs.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Also write the log–log plot of the merged sweep (SVG) to FILE.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The stability suite: run every scene of DIR as fits it and print the table.
    Suite {
        /// The directory of scenes (default golden/scenes/extreme).
        #[arg(default_value = "golden/scenes/extreme")]
        dir: PathBuf,
    },
    /// Rigid inverse kinematics and inverse dynamics on the solver grid, as CSV.
    Rigid {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
    },
}

/// `--solver`'s values, by [`InverseSolver::name`], in the order `--help` lists them.
impl ValueEnum for InverseSolver {
    fn value_variants<'a>() -> &'a [Self] {
        &[
            InverseSolver::Stable,
            InverseSolver::Horizon,
            InverseSolver::Bisection,
        ]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

/// `--interp`'s values, by [`Interp::name`].
impl ValueEnum for Interp {
    fn value_variants<'a>() -> &'a [Self] {
        Interp::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}
