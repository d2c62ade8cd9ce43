//! `flexlink`: the command line over the library (SPEC §4). It parses the arguments, calls
//! [`flexlink::run::command`] and writes what it returns; every error is one line on stderr
//! and a non-zero exit.

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use flexlink::cli::{Cli, Command};
use flexlink::model::Model;
use flexlink::output::file::{check_outputs, write_atomic};
use flexlink::output::rows::to_csv;
use flexlink::output::{check, matrices};
use flexlink::run::InverseSolver;
use flexlink::run::command::{self, Progress};
use flexlink::scene::Scene;
use flexlink::simulate::forces::ForceInput;
use std::io::Write;
use std::path::{Path, PathBuf};

fn load(path: &Path) -> Result<(Scene, Model)> {
    let scene = Scene::from_file(path)?;
    let model = Model::from_robot(&scene.robot)?;
    Ok((scene, model))
}

/// The paths that are given, as a list.
fn given<'a>(paths: &[Option<&'a PathBuf>]) -> Vec<&'a Path> {
    paths.iter().flatten().map(|p| p.as_path()).collect()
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

/// A progress bar on stderr, drawn on the first report (hidden when stderr is not a terminal).
#[derive(Default)]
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
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// The CSV of a command's rows, its error naming the scene.
fn table<R: serde::Serialize + Default>(s: &Scene, rows: &[R]) -> Result<Vec<u8>> {
    to_csv(rows).map_err(|e| anyhow!("{}: {e}", s.source))
}

/// Prints the scene's warnings on stderr, one a line.
fn warn(s: &Scene, warnings: &[String]) {
    for w in warnings {
        eprintln!("flexlink: warning: {}: {w}", s.source);
    }
}

/// The error of a run that stopped early, with what it wrote.
fn stopped(s: &Scene, why: &dyn std::fmt::Display, written: usize, total: usize) -> anyhow::Error {
    anyhow!("{}: {why} ({written} of {total} steps written)", s.source)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { scene, json } => {
            let (s, m) = load(&scene)?;
            let r = check::report(&s, &m);
            match json {
                true => println!("{}", serde_json::to_string_pretty(&r)?),
                false => print!("{}", r.to_text()),
            }
        }
        Command::Matrices { scene, state } => {
            let (_, m) = load(&scene)?;
            let text = std::fs::read_to_string(&state)
                .with_context(|| format!("cannot read state file {}", state.display()))?;
            let at = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", state.display());
            let st: matrices::State = serde_json::from_str(&text).map_err(|e| at(&e))?;
            let out = matrices::matrices(&m, &st).map_err(|e| at(&e))?;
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
            check_outputs(
                &given(&[Some(&scene), forces.as_ref()]),
                &given(&[output.as_ref()]),
            )?;
            let (s, m) = load(&scene)?;
            let source = forces.as_ref().map(|p| p.display().to_string());
            let read = match &forces {
                Some(p) => Some(ForceInput::from_csv(p, interp == "linear")?),
                None => None,
            };
            let k = substeps.map(|k| k as usize);
            let mut bar = Bar::default();
            let forces = read.zip(source.as_deref());
            let r = command::simulate(&s, &m, forces, k, &mut |p| bar.report(p))?;
            drop(bar);
            let rows = r.records();
            write_out(output.as_deref(), &table(&s, &rows)?)?;
            warn(&s, &r.outcome.warnings);
            if let Some(e) = &r.outcome.failure {
                return Err(stopped(&s, e, rows.len().saturating_sub(1), r.steps));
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
            let figures = plots.as_deref().map(flexlink::output::plots::figure_paths);
            let mut outs = given(&[output.as_ref(), pre.as_ref()]);
            outs.extend(figures.iter().flatten().map(PathBuf::as_path));
            check_outputs(&[&scene], &outs)?;
            let (s, m) = load(&scene)?;
            let solver = InverseSolver::from_name(&solver)
                .ok_or_else(|| anyhow!("--solver: unknown solver `{solver}`"))?;
            if solver != InverseSolver::Horizon && pre.is_some() {
                return Err(anyhow!("--pre needs --solver horizon"));
            }
            let mut bar = Bar::default();
            let r = command::inverse(&s, &m, solver, &mut |p| bar.report(p))?;
            drop(bar);
            write_out(output.as_deref(), &table(&s, &r.records())?)?;
            if let Some(p) = &pre {
                write_atomic(p, &table(&s, &r.pre)?)?;
            }
            warn(&s, &r.warnings);
            let text = match json {
                true => serde_json::to_string(&r.summary)?,
                false => r.summary.to_string(),
            };
            match output {
                Some(_) => println!("{text}"),
                None => eprintln!("{text}"),
            }
            if let Some(dir) = &plots {
                let duration = s.solver.as_ref().map_or(f64::INFINITY, |sv| sv.duration);
                flexlink::output::plots::inverse_figures(&r.outcome.rows, &m, duration, dir)?;
            }
            if let Some(why) = &r.summary.stopped {
                let (done, total) = (r.summary.steps_written, r.summary.steps_total);
                return Err(stopped(&s, why, done, total));
            }
        }
        Command::PaperCheck { json } => {
            let entries = flexlink::paper::paper_check()?;
            match json {
                true => println!("{}", serde_json::to_string_pretty(&entries)?),
                false => print!("{}", flexlink::paper::report_text(&entries)),
            }
        }
        Command::Sweep {
            scene,
            output,
            plot,
            shard,
        } => {
            check_outputs(&[&scene], &given(&[output.as_ref(), plot.as_ref()]))?;
            let s = Scene::from_file(&scene)?;
            let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let rows = command::sweep(&s, shard.as_deref(), &mut |done, total, r| {
                if tty {
                    eprintln!("flexlink: sweep {done}/{total}: {}", r.describe());
                }
            })?;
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
            check_outputs(&ins, &given(&[Some(&output), plot.as_ref()]))?;
            let rows = command::merge(&ins)?;
            write_atomic(&output, &flexlink::sweep::to_csv(&rows)?)?;
            if let Some(p) = &plot {
                let title = format!("error against run time: {}", output.display());
                flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&rows), &title, p)?;
            }
        }
        Command::Suite { dir } => print!("{}", command::suite(&dir)?),
        Command::Rigid { scene, output } => {
            check_outputs(&[&scene], &given(&[output.as_ref()]))?;
            let (s, m) = load(&scene)?;
            write_out(output.as_deref(), &table(&s, &command::rigid(&s, &m)?)?)?;
        }
    }
    Ok(())
}

/// The arguments, or exit: `--help` and `--version` print as clap prints them; a usage error
/// is one line (clap's message up to its usage block) and exit code 2.
fn parse() -> Cli {
    use clap::error::ErrorKind as K;
    Cli::try_parse().unwrap_or_else(|e| {
        if matches!(
            e.kind(),
            K::DisplayHelp | K::DisplayVersion | K::DisplayHelpOnMissingArgumentOrSubcommand
        ) {
            e.exit()
        }
        let text = e.to_string();
        let lines: Vec<&str> = text
            .lines()
            .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        eprintln!("flexlink: {}", lines.join(" "));
        std::process::exit(2)
    })
}

fn main() {
    let cli = parse();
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
