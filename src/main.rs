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
use flexlink::run::command::{self, Progress};
use flexlink::run::{Interp, InverseSolver};
use flexlink::scene::Scene;
use flexlink::simulate::forces::ForceInput;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The scene read from `path` and its model.
fn load(path: &Path) -> Result<(Scene, Model)> {
    let scene = Scene::from_file(path)?;
    let model = Model::from_robot(&scene.robot).map_err(|e| anyhow!("{}: {e}", scene.source))?;
    Ok((scene, model))
}

/// The paths that are given, as a list.
fn given<'a>(paths: &[Option<&'a Path>]) -> Vec<&'a Path> {
    paths.iter().flatten().copied().collect()
}

/// Writes `bytes` to the file `output` whole, or to stdout ([`print_out`]).
fn write_out(output: Option<&Path>, bytes: &[u8]) -> Result<()> {
    match output {
        Some(p) => Ok(write_atomic(p, bytes)?),
        None => print_out(bytes),
    }
}

/// Writes `bytes` to stdout and flushes them. A closed pipe (`| head`, `| true`) is the
/// reader's choice and ends the output quietly; any other failure (a full disk,
/// `> /dev/full`) is an error naming stdout.
fn print_out(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to stdout"),
    }
}

/// `text` and a line end on stdout ([`print_out`]).
fn print_line(text: &str) -> Result<()> {
    print_out(format!("{text}\n").as_bytes())
}

/// `text` as one line on stderr. A stderr that cannot be written (closed, full) loses the
/// line: there is nowhere left to report that.
fn note(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// When stderr is not a terminal, the first progress line after this long \[s\] …
const FIRST_LINE: f64 = 2.0;
/// … and then one line at most this often \[s\] (a log's convention: visible, not flooding).
const LINE_EVERY: f64 = 5.0;

/// Progress on stderr: a bar on a terminal (drawn on the first report); otherwise an
/// occasional line ([`FIRST_LINE`], [`LINE_EVERY`]), so that a long run in a log or a CI job
/// shows it is alive.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
    tty: bool,
    start: std::time::Instant,
    next_line: f64,
}

impl Default for Bar {
    fn default() -> Bar {
        Bar {
            bar: None,
            tty: std::io::IsTerminal::is_terminal(&std::io::stderr()),
            start: std::time::Instant::now(),
            next_line: FIRST_LINE,
        }
    }
}

impl Bar {
    fn report(&mut self, p: Progress) {
        let (done, total, unit, cost) = match p {
            Progress::Step { done, total } => (done, total, "steps", None),
            Progress::Iteration { done, total, cost } => (done, total, "iterations", Some(cost)),
        };
        if !self.tty {
            let elapsed = self.start.elapsed().as_secs_f64();
            if elapsed >= self.next_line {
                self.next_line = elapsed + LINE_EVERY;
                let cost = cost.map_or(String::new(), |c| format!(", cost {c:.3e} m^2"));
                note(&format!(
                    "flexlink: progress: {done}/{total} {unit}{cost}, {elapsed:.0} s"
                ));
            }
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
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
        if let Some(b) = &self.bar {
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
        note(&format!("flexlink: warning: {}: {w}", s.source));
    }
}

/// The error of a run that stopped early, with what it wrote.
fn stopped(s: &Scene, why: &dyn std::fmt::Display, written: usize, total: usize) -> anyhow::Error {
    anyhow!("{}: {why} ({written} of {total} steps written)", s.source)
}

/// Runs the parsed command: each arm calls the library and prints or writes what it returns.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { scene, json } => check_cmd(&scene, json),
        Command::Matrices { scene, state } => matrices_cmd(&scene, &state),
        Command::Modes { scene, q1, q2 } => modes_cmd(&scene, q1, q2),
        Command::Simulate {
            scene,
            forces,
            interp,
            substeps,
            output,
        } => simulate_cmd(
            &scene,
            forces.as_deref(),
            interp,
            substeps,
            output.as_deref(),
        ),
        Command::Inverse {
            scene,
            output,
            plots,
            solver,
            pre,
            json,
        } => {
            let outs = Outputs {
                csv: output.as_deref(),
                plots: plots.as_deref(),
                pre: pre.as_deref(),
            };
            inverse_cmd(&scene, solver, outs, json)
        }
        Command::PaperCheck { json } => paper_check_cmd(json),
        Command::Sweep {
            scene,
            output,
            plot,
            shard,
        } => sweep_cmd(&scene, output.as_deref(), plot.as_deref(), shard.as_deref()),
        Command::Merge {
            output,
            inputs,
            plot,
        } => merge_cmd(&output, &inputs, plot.as_deref()),
        Command::Suite { dir } => print_out(command::suite(&dir)?.as_bytes()),
        Command::Rigid { scene, output } => rigid_cmd(&scene, output.as_deref()),
    }
}

/// `flexlink check`: the resolved model, as text or JSON.
fn check_cmd(scene: &Path, json: bool) -> Result<()> {
    let (s, m) = load(scene)?;
    let r = check::report(&s, &m);
    match json {
        true => print_line(&serde_json::to_string_pretty(&r)?),
        false => print_out(r.to_text().as_bytes()),
    }
}

/// `flexlink matrices`: the matrices at the state read from `state`, as JSON.
fn matrices_cmd(scene: &Path, state: &Path) -> Result<()> {
    let (_, m) = load(scene)?;
    let text = std::fs::read_to_string(state)
        .with_context(|| format!("cannot read state file {}", state.display()))?;
    let at = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", state.display());
    let st: matrices::State = serde_json::from_str(&text).map_err(|e| at(&e))?;
    let out = matrices::matrices(&m, &st).map_err(|e| at(&e))?;
    print_line(&serde_json::to_string(&out)?)
}

/// `flexlink modes`: the natural frequencies, as JSON.
fn modes_cmd(scene: &Path, q1: Option<f64>, q2: Option<f64>) -> Result<()> {
    let (s, m) = load(scene)?;
    let w = command::modes(&s, &m, q1, q2)?;
    let hz: Vec<f64> = w.iter().map(|w| w / std::f64::consts::TAU).collect();
    print_line(&serde_json::json!({"omega": w, "hz": hz}).to_string())
}

/// `flexlink simulate`: the forward run's rows, under the forces read from `forces` if given.
fn simulate_cmd(
    scene: &Path,
    forces: Option<&Path>,
    interp: Interp,
    substeps: Option<u64>,
    output: Option<&Path>,
) -> Result<()> {
    check_outputs(&given(&[Some(scene), forces]), &given(&[output]))?;
    let (s, m) = load(scene)?;
    let source = forces.map(|p| p.display().to_string());
    let read = match forces {
        Some(p) => Some(ForceInput::from_csv(p, interp.is_linear())?),
        None => None,
    };
    let k = substeps.map(|k| k as usize);
    let mut bar = Bar::default();
    let forces = read.zip(source.as_deref());
    let r = command::simulate(&s, &m, forces, k, &mut |p| bar.report(p))?;
    drop(bar);
    let rows = r.records();
    write_out(output, &table(&s, &rows)?)?;
    warn(&s, &r.outcome.warnings);
    if let Some(e) = &r.outcome.failure {
        return Err(stopped(&s, e, rows.len().saturating_sub(1), r.steps));
    }
    Ok(())
}

/// Where `flexlink inverse` writes: the rows (else stdout), the figures, the pre-actuation.
struct Outputs<'a> {
    csv: Option<&'a Path>,
    plots: Option<&'a Path>,
    pre: Option<&'a Path>,
}

/// `flexlink inverse`: the rows, the pre-actuation forces, the warnings, the summary (on
/// stdout with `-o`, else on stderr) and the figures; an error where the run stopped.
fn inverse_cmd(scene: &Path, solver: InverseSolver, out: Outputs, json: bool) -> Result<()> {
    let figures = out.plots.map(flexlink::output::plots::figure_paths);
    let mut outs = given(&[out.csv, out.pre]);
    outs.extend(figures.iter().flatten().map(PathBuf::as_path));
    check_outputs(&[scene], &outs)?;
    let (s, m) = load(scene)?;
    if solver != InverseSolver::Horizon && out.pre.is_some() {
        return Err(anyhow!("--pre needs --solver horizon"));
    }
    let mut bar = Bar::default();
    let r = command::inverse(&s, &m, solver, &mut |p| bar.report(p))?;
    drop(bar);
    write_out(out.csv, &table(&s, &r.records())?)?;
    if let Some(p) = out.pre {
        write_atomic(p, &table(&s, &r.pre)?)?;
    }
    warn(&s, &r.warnings);
    let text = match json {
        true => serde_json::to_string(&r.summary)?,
        false => r.summary.to_string(),
    };
    match out.csv {
        Some(_) => print_line(&text)?,
        None => note(&text),
    }
    if let Some(dir) = out.plots {
        let duration = s.solver.as_ref().map_or(f64::INFINITY, |sv| sv.duration);
        flexlink::output::plots::inverse_figures(&r.outcome.rows, &m, duration, dir)?;
    }
    if let Some(why) = &r.summary.stopped {
        let (done, total) = (r.summary.steps_written, r.summary.steps_total);
        return Err(stopped(&s, why, done, total));
    }
    Ok(())
}

/// `flexlink paper-check`: the paper's formulas against the derived ones, as text or JSON.
fn paper_check_cmd(json: bool) -> Result<()> {
    let entries = flexlink::paper::paper_check()?;
    match json {
        true => print_line(&serde_json::to_string_pretty(&entries)?),
        false => print_out(flexlink::paper::report_text(&entries).as_bytes()),
    }
}

/// `flexlink sweep`: the sweep's rows (its progress on a terminal) and its plot.
fn sweep_cmd(
    scene: &Path,
    output: Option<&Path>,
    plot: Option<&Path>,
    shard: Option<&str>,
) -> Result<()> {
    check_outputs(&[scene], &given(&[output, plot]))?;
    let s = Scene::from_file(scene)?;
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let rows = command::sweep(&s, shard, &mut |done, total, r| {
        if tty {
            note(&format!("flexlink: sweep {done}/{total}: {}", r.describe()));
        }
    })?;
    write_out(output, &flexlink::sweep::to_csv(&rows)?)?;
    if let Some(p) = plot {
        let title = format!("error against run time: {}", s.source);
        flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&rows), &title, p)?;
    }
    Ok(())
}

/// `flexlink merge`: the shards joined into `output`, and the plot.
fn merge_cmd(output: &Path, inputs: &[PathBuf], plot: Option<&Path>) -> Result<()> {
    let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    check_outputs(&ins, &given(&[Some(output), plot]))?;
    let rows = command::merge(&ins)?;
    write_atomic(output, &flexlink::sweep::to_csv(&rows)?)?;
    if let Some(p) = plot {
        let title = format!("error against run time: {}", output.display());
        flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&rows), &title, p)?;
    }
    Ok(())
}

/// `flexlink rigid`: the rigid rows.
fn rigid_cmd(scene: &Path, output: Option<&Path>) -> Result<()> {
    check_outputs(&[scene], &given(&[output]))?;
    let (s, m) = load(scene)?;
    write_out(output, &table(&s, &command::rigid(&s, &m)?)?)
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
        note(&format!("flexlink: {}", lines.join(" ")));
        std::process::exit(2)
    })
}

/// A file-size limit (`ulimit -f`) reached by a write kills the process with SIGXFSZ by
/// default, before [`write_atomic`] can remove its temporary; ignored, the write fails with
/// EFBIG instead and is reported as any failed write.
fn ignore_file_size_signal() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN at start-up, before any thread runs,
    // installs no handler code.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

fn main() {
    ignore_file_size_signal();
    let cli = parse();
    if let Err(e) = run(cli) {
        // One line: the chain of causes joined.
        let msg = e
            .chain()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(": ");
        note(&format!("flexlink: error: {}", msg.replace('\n', " ")));
        std::process::exit(1);
    }
}
