//! `flexlink`: the command line over the library (SPEC §4). It parses the arguments, calls
//! [`flexlink::run::command`] and writes what it returns; every error is one line on stderr
//! and a non-zero exit.

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand};
use flexlink::model::Model;
use flexlink::output::file::{check_outputs, write_atomic};
use flexlink::output::rows::{InverseRecord, SimulateRecord, to_csv};
use flexlink::output::{check, matrices};
use flexlink::run::InverseSolver;
use flexlink::run::command::{self, Progress};
use flexlink::scene::Scene;
use flexlink::simulate::forces::ForceInput;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "flexlink",
    version,
    about = "Dynamics of two-link planar flexible robots (My & Bien 2020)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// A real number on the command line that must be finite.
fn finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

#[derive(Subcommand)]
enum Command {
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
        #[arg(long, default_value = "hold", value_parser = ["hold", "linear"])]
        interp: String,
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
        /// The inverse solver: `horizon` (the whole-horizon least-squares inverse, default) or
        /// `bisection` (the paper's causal algorithm).
        #[arg(long, default_value = "horizon", value_parser = ["horizon", "bisection"])]
        solver: String,
        /// With `solver.pre_actuation`: write the pre-actuation forces (t,f1,f2; row j held
        /// over (t_j − Δt, t_j], t ≤ 0) to this CSV.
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

fn load(path: &Path) -> Result<(Scene, Model)> {
    let scene = Scene::from_file(path)?;
    let model = Model::from_scene(&scene)?;
    Ok((scene, model))
}

/// Writes `bytes` to the file `output` whole, or to stdout.
fn write_out(output: Option<&Path>, bytes: &[u8]) -> Result<()> {
    match output {
        Some(p) => Ok(write_atomic(p, bytes)?),
        None => match std::io::stdout().write_all(bytes) {
            // A closed pipe (`| head`) is the reader's choice, not an error.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            r => Ok(r?),
        },
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal; `report` feeds it.
struct Bar(Option<indicatif::ProgressBar>);

impl Bar {
    fn report(&mut self, p: Progress) {
        let (done, total, unit, cost) = match p {
            Progress::Step { done, total } => (done, total, "steps", None),
            Progress::Iteration { done, total, cost } => (done, total, "iterations", Some(cost)),
        };
        let bar = self.0.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total as u64),
                indicatif::ProgressDrawTarget::stderr(),
            );
            let template = format!("{{bar:40}} {{pos}}/{{len}} {unit} {{elapsed}} {{msg}}");
            if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
                bar.set_style(style);
            }
            bar
        });
        bar.set_position(done as u64);
        if let Some(c) = cost {
            bar.set_message(format!("cost {c:.3e} m^2"));
        }
    }
    fn finish(self) {
        if let Some(b) = self.0 {
            b.finish_and_clear();
        }
    }
}

fn warn(scene: &Scene, warnings: &[String]) {
    for w in warnings {
        eprintln!("flexlink: warning: {}: {w}", scene.source);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { scene, json } => {
            let (s, m) = load(&scene)?;
            let r = check::report(&s, &m);
            let text = if json {
                serde_json::to_string_pretty(&r)? + "\n"
            } else {
                r.to_text()
            };
            write_out(None, text.as_bytes())?;
        }
        Command::Matrices { scene, state } => {
            let (_, m) = load(&scene)?;
            let text = std::fs::read_to_string(&state)
                .with_context(|| format!("cannot read state file {}", state.display()))?;
            let st: matrices::State =
                serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", state.display()))?;
            let out =
                matrices::matrices(&m, &st).map_err(|e| anyhow!("{}: {e}", state.display()))?;
            println!("{}", serde_json::to_string(&out)?);
        }
        Command::Modes { scene, q1, q2 } => {
            let (s, m) = load(&scene)?;
            let w = command::modes(&s, &m, q1, q2)?;
            let hz: Vec<f64> = w.iter().map(|w| w / std::f64::consts::TAU).collect();
            println!("{}", serde_json::json!({"omega": w, "hz": hz}));
        }
        Command::Simulate {
            scene,
            forces,
            interp,
            substeps,
            output,
        } => {
            let inputs = [Some(scene.as_path()), forces.as_deref()];
            check_outputs(
                &inputs.into_iter().flatten().collect::<Vec<_>>(),
                &output.as_deref().into_iter().collect::<Vec<_>>(),
            )?;
            let (s, m) = load(&scene)?;
            let table = match &forces {
                Some(p) => Some((
                    ForceInput::from_csv(p, interp == "linear")?,
                    p.display().to_string(),
                )),
                None => None,
            };
            let mut bar = Bar(None);
            let r = command::simulate(
                &s,
                &m,
                table.as_ref().map(|(t, f)| (t.clone(), f.as_str())),
                substeps.map(|k| k as usize),
                &mut |p| bar.report(p),
            )?;
            bar.finish();
            let rows: Vec<SimulateRecord> =
                r.outcome.rows.iter().map(SimulateRecord::from).collect();
            write_out(
                output.as_deref(),
                &to_csv(&rows).map_err(|e| anyhow!("{}: {e}", s.source))?,
            )?;
            warn(&s, &r.outcome.warnings);
            if let Some(e) = r.outcome.failure {
                return Err(anyhow!(
                    "{}: {e} ({} of {} steps written)",
                    s.source,
                    rows.len().saturating_sub(1),
                    r.steps
                ));
            }
        }
        Command::Inverse {
            scene,
            output,
            plots,
            solver,
            pre,
            json,
        } => {
            // The figures go into DIR, which is created if missing: its files are outputs where
            // it exists, else DIR itself must be creatable (a new name in an existing directory).
            let figures: Vec<PathBuf> = match &plots {
                Some(d) if d.is_dir() => flexlink::output::plots::FIGURES
                    .iter()
                    .map(|f| d.join(f))
                    .collect(),
                Some(d) => vec![d.clone()],
                None => vec![],
            };
            let outs: Vec<&Path> = output
                .iter()
                .chain(&pre)
                .chain(&figures)
                .map(PathBuf::as_path)
                .collect();
            check_outputs(&[&scene], &outs)?;
            let (s, m) = load(&scene)?;
            let solver = InverseSolver::from_name(&solver)
                .ok_or_else(|| anyhow!("--solver: unknown solver `{solver}`"))?;
            if solver != InverseSolver::Horizon && pre.is_some() {
                return Err(anyhow!("--pre needs --solver horizon"));
            }
            let mut bar = Bar(None);
            let r = command::inverse(&s, &m, solver, &mut |p| bar.report(p))?;
            bar.finish();
            let rows: Vec<InverseRecord> = r.outcome.rows.iter().map(InverseRecord::from).collect();
            write_out(
                output.as_deref(),
                &to_csv(&rows).map_err(|e| anyhow!("{}: {e}", s.source))?,
            )?;
            if let Some(p) = &pre {
                write_atomic(
                    p,
                    &to_csv(&r.pre).map_err(|e| anyhow!("{}: {e}", s.source))?,
                )?;
            }
            warn(&s, &r.warnings);
            let text = if json {
                serde_json::to_string(&r.summary)?
            } else {
                r.summary.to_string()
            };
            if output.is_some() {
                println!("{text}")
            } else {
                eprintln!("{text}")
            }
            if let Some(dir) = &plots {
                flexlink::output::plots::inverse_figures(&r.outcome.rows, &m, dir)?;
            }
            if let Some(why) = &r.summary.stopped {
                return Err(anyhow!(
                    "{}: {why} ({} of {} steps written)",
                    s.source,
                    r.summary.steps_written,
                    r.summary.steps_total
                ));
            }
        }
        Command::PaperCheck { json } => {
            let entries = flexlink::paper::paper_check()?;
            if json {
                println!("{}", serde_json::to_string_pretty(&entries)?);
            } else {
                print!("{}", flexlink::paper::report_text(&entries));
            }
        }
        Command::Sweep {
            scene,
            output,
            plot,
            shard,
        } => {
            let outs: Vec<&Path> = output.iter().chain(&plot).map(PathBuf::as_path).collect();
            check_outputs(&[&scene], &outs)?;
            let s = Scene::from_file(&scene)?;
            let shard = match shard {
                Some(t) => flexlink::sweep::parse_shard(&t)?,
                None => (1, 1),
            };
            let plan = flexlink::sweep::default_plan(&s)?;
            let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let rows = flexlink::sweep::sweep(&s, &plan, shard, &mut |done, total, r| {
                if tty {
                    eprintln!("flexlink: sweep {done}/{total}: {}", r.describe());
                }
            })?;
            let rows = flexlink::sweep::records(&rows);
            write_out(output.as_deref(), &flexlink::sweep::to_csv(&rows)?)?;
            if let Some(p) = &plot {
                let title = format!("error against run time: {}", s.source);
                flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&rows), &title, p)?;
            }
        }
        Command::Merge {
            output,
            inputs,
            plot,
        } => {
            let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
            let outs: Vec<&Path> = std::iter::once(&output)
                .chain(&plot)
                .map(PathBuf::as_path)
                .collect();
            check_outputs(&ins, &outs)?;
            let mut texts = vec![];
            for p in &inputs {
                let t = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read {}", p.display()))?;
                texts.push((p.display().to_string(), t));
            }
            let rows = flexlink::sweep::merge(&texts)?;
            write_atomic(&output, &flexlink::sweep::to_csv(&rows)?)?;
            if let Some(p) = &plot {
                let title = format!("error against run time: {}", output.display());
                flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&rows), &title, p)?;
            }
        }
        Command::Suite { dir } => {
            let cases = flexlink::suite::cases(&dir)
                .with_context(|| format!("cannot read the suite directory {}", dir.display()))?;
            if cases.is_empty() {
                return Err(anyhow!("{}: no scene files (*.toml)", dir.display()));
            }
            let all: Vec<_> = cases
                .iter()
                .flat_map(|c| flexlink::suite::run_case(c))
                .collect();
            print!("{}", flexlink::suite::table(&all));
        }
        Command::Rigid { scene, output } => {
            check_outputs(
                &[&scene],
                &output.as_deref().into_iter().collect::<Vec<_>>(),
            )?;
            let (s, m) = load(&scene)?;
            let rows = command::rigid(&s, &m)?;
            write_out(
                output.as_deref(),
                &to_csv(&rows).map_err(|e| anyhow!("{}: {e}", s.source))?,
            )?;
        }
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        // One line: the chain of causes joined.
        let msg = e
            .chain()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(": ");
        eprintln!("flexlink: error: {}", msg.replace('\n', " "));
        std::process::exit(1);
    }
}
