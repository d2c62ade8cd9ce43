//! `flexlink`: the command line over the library (SPEC §4). Parses, calls, serializes.

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand};
use flexlink::model::Model;
use flexlink::modes::natural_frequencies;
use flexlink::output::{check, matrices};
use flexlink::rigid::{inverse_kinematics, rigid_trajectory};
use flexlink::scene::Scene;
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
        /// Locked q1 \[m or rad\] (default: the trajectory's start).
        #[arg(long, allow_negative_numbers = true)]
        q1: Option<f64>,
        /// Locked q2 \[m or rad\] (default: the trajectory's start).
        #[arg(long, allow_negative_numbers = true)]
        q2: Option<f64>,
    },
    /// Forward dynamics on the solver grid, as CSV.
    Simulate {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Joint forces: CSV with columns t,f1,f2 (more allowed); overrides the scene's drive.
        #[arg(long)]
        forces: Option<PathBuf>,
        /// How to read --forces between rows: `hold` (row i over (t_{i-1}, t_i], default) or `linear`.
        #[arg(long, default_value = "hold", value_parser = ["hold", "linear"])]
        interp: String,
        /// Integrator substeps per grid step, overriding the scene's `solver.substeps` (and the
        /// automatic choice); replay `inverse --solver horizon` forces with the substeps its
        /// summary names (`solver.horizon_substeps`).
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
        /// The inverse solver: `bisection` (the paper's causal algorithm) or `horizon` (the
        /// whole-horizon least-squares inverse).
        #[arg(long, default_value = "bisection", value_parser = ["bisection", "horizon"])]
        solver: String,
        /// `--solver horizon` with `solver.pre_actuation`: write the pre-actuation forces
        /// (t,f1,f2; row j held over (t_j − Δt, t_j], t ≤ 0) to this CSV.
        #[arg(long)]
        pre: Option<PathBuf>,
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

/// Checks, before a command runs, that each output file can be written: not a directory, in
/// a directory that exists — so that a long solve does not end in "cannot write".
fn check_outputs(paths: &[Option<&Path>]) -> Result<()> {
    for p in paths.iter().flatten() {
        if p.is_dir() {
            return Err(anyhow!("cannot write {}: it is a directory", p.display()));
        }
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(anyhow!(
                "cannot write {}: no directory {}",
                p.display(),
                dir.display()
            ));
        }
    }
    Ok(())
}

fn write_out(output: Option<&Path>, text: &str) -> Result<()> {
    match output {
        Some(p) => std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display())),
        None => match std::io::stdout().write_all(text.as_bytes()) {
            // A closed pipe (`| head`) is the reader's choice, not an error.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            r => Ok(r?),
        },
    }
}

fn progress_bar(len: usize) -> indicatif::ProgressBar {
    // Hidden automatically when stderr is not a terminal.
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed}")
    {
        bar.set_style(style);
    }
    bar
}

/// The scene's substeps, or the automatic choice for the implicit integrator
/// (`flexlink::integrate::auto_substeps`) when the scene does not set them.
fn substeps_for(sv: &flexlink::scene::Solver, m: &Model, q0: [f64; 2]) -> usize {
    match (
        sv.substeps_given,
        flexlink::integrate::Method::from_solver(sv),
    ) {
        (true, _) => sv.substeps,
        (false, flexlink::integrate::Method::GeneralizedAlpha { .. }) => {
            flexlink::integrate::auto_substeps(m, q0, sv.duration / sv.steps as f64)
        }
        (false, _) => 1,
    }
}

/// The rigid IK of the trajectory's start (zeros without a trajectory or outside the workspace).
fn traj_start(s: &Scene, m: &Model) -> [f64; 2] {
    s.trajectory
        .as_ref()
        .and_then(|t| {
            inverse_kinematics(&m.geometry, s.joints.branch, 0.0, t.derivatives(0.0).0).ok()
        })
        .unwrap_or([0.0; 2])
}

fn simulate(
    scene: &Path,
    forces: Option<&Path>,
    linear: bool,
    substeps: Option<u64>,
    output: Option<&Path>,
) -> Result<()> {
    use flexlink::simulate::{Grid, JointDrive, Simulation, forces::ForceInput};
    use flexlink::trajectory::Drive;
    let (s, m) = load(scene)?;
    let solver = s.solver.as_ref().ok_or_else(|| {
        anyhow!(
            "{}: `flexlink simulate` needs a [solver] section (duration, steps)",
            s.source
        )
    })?;
    let drive = match (forces, &s.drive) {
        (Some(p), _) => JointDrive::Forces(ForceInput::from_csv(p, linear)?),
        (None, Some(Drive::Forces { f1, f2 })) => {
            JointDrive::Forces(ForceInput::Expr([f1.clone(), f2.clone()]))
        }
        (None, Some(Drive::Motion { q1, q2 })) => JointDrive::Motion([q1.clone(), q2.clone()]),
        (None, None) => JointDrive::Forces(ForceInput::Zero),
    };
    let (q0, qd0) = match (&s.initial, &s.trajectory) {
        (Some(i), _) => (i.q, i.qd),
        (None, Some(t)) => {
            let st = flexlink::rigid::path_state(&m.geometry, s.joints.branch, t, 0.0)
                .map_err(|e| anyhow!("{}: trajectory start: {e}", s.source))?;
            (st.q, st.qd)
        }
        (None, None) => ([0.0; 2], [0.0; 2]),
    };
    // The same substeps as `inverse` picks, so that an inverse output replays as it ran
    // (`--substeps` for the horizon solver's own, finer integration).
    let grid = Grid {
        duration: solver.duration,
        steps: solver.steps,
        substeps: substeps.map_or_else(|| substeps_for(solver, &m, q0), |k| k as usize),
    };
    let mut stepper = flexlink::integrate::Method::from_solver(solver).stepper();
    let bar = progress_bar(grid.steps);
    let outcome = Simulation::new(&m, &drive).run(stepper.as_mut(), grid, q0, qd0, &mut |i| {
        bar.set_position(i as u64)
    });
    bar.finish_and_clear();
    let mut csv = String::from("t,q1,q2,q1d,q2d,f1,f2,tip_x,tip_y,w_tip,slope_tip,energy\n");
    for r in &outcome.rows {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.t,
            r.q[0],
            r.q[1],
            r.qd[0],
            r.qd[1],
            r.f[0],
            r.f[1],
            r.tip[0],
            r.tip[1],
            r.w_tip,
            r.slope_tip,
            r.energy
        ));
    }
    write_out(output, &csv)?;
    for w in &outcome.warnings {
        eprintln!("flexlink: warning: {}: {w}", s.source);
    }
    if let Some(e) = outcome.failure {
        return Err(anyhow!(
            "{}: {e} ({} of {} steps written)",
            s.source,
            outcome.rows.len().saturating_sub(1),
            grid.steps
        ));
    }
    Ok(())
}

fn inverse(
    scene: &Path,
    output: Option<&Path>,
    plots: Option<&Path>,
    solver: &str,
    pre: Option<&Path>,
) -> Result<()> {
    use flexlink::inverse::bisection::{Settings, Step4, solve};
    let (s, m) = load(scene)?;
    let traj = s.trajectory.as_ref().ok_or_else(|| {
        anyhow!(
            "{}: `flexlink inverse` needs a [trajectory] section",
            s.source
        )
    })?;
    let sv = s
        .solver
        .as_ref()
        .ok_or_else(|| anyhow!("{}: `flexlink inverse` needs a [solver] section", s.source))?;
    let step4 = Step4::from_name(&sv.step4).ok_or_else(|| {
        anyhow!(
            "{}: key `solver.step4`: unknown reading `{}`",
            s.source,
            sv.step4
        )
    })?;
    let substeps = substeps_for(sv, &m, traj_start(&s, &m));
    if solver != "horizon" && pre.is_some() {
        return Err(anyhow!("--pre needs --solver horizon"));
    }
    let start = std::time::Instant::now();
    let (o, extra) = if solver == "horizon" {
        let (o, extra) = horizon(&s, &m, traj, sv, pre)?;
        (o, Some(extra))
    } else {
        let settings = Settings {
            duration: sv.duration,
            steps: sv.steps,
            epsilon: sv.epsilon,
            kappa: sv.kappa,
            max_iterations: sv.max_iterations,
            step4,
            branch: s.joints.branch,
            substeps,
        };
        let method = flexlink::integrate::Method::from_solver(sv);
        let bar = progress_bar(sv.steps);
        let o = solve(&m, traj, settings, method, &mut |i| {
            bar.set_position(i as u64)
        });
        bar.finish_and_clear();
        let extra = bisection_self_check(&s, &m, &o, traj, &settings, method);
        (o, Some(extra))
    };
    let wall = start.elapsed().as_secs_f64();
    let mut csv = String::from(
        "t,q1,q2,q1_rigid,q2_rigid,f1,f2,f1_rigid,f2_rigid,tip_x,tip_y,w_tip,slope_tip,delta,tip_error,iterations\n",
    );
    for r in &o.rows {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.t,
            r.q[0],
            r.q[1],
            r.q_rigid[0],
            r.q_rigid[1],
            r.f[0],
            r.f[1],
            r.f_rigid[0],
            r.f_rigid[1],
            r.tip[0],
            r.tip[1],
            r.w_tip,
            r.slope_tip,
            r.delta,
            r.tip_error,
            r.iterations
        ));
    }
    write_out(output, &csv)?;
    let mut summary = format!(
        "summary: steps {}/{}, max delta {:e} m, max tip error {:e} m, rms tip error {:e} m, failed steps {}, forward integrations {}, wall {:.3} s",
        o.rows.len().saturating_sub(1),
        sv.steps,
        o.max_delta(),
        o.max_tip_error(),
        o.rms_tip_error(),
        o.failed_steps,
        o.forward_integrations,
        wall
    );
    let fm = o.force_maxima();
    let unit = |k: usize| if m.is_revolute(k) { "N·m" } else { "N" };
    for k in 0..2 {
        summary.push_str(&format!(
            ", max |f{j}| {:e} {u} (rigid {:e})",
            fm.held[k],
            fm.rigid[k],
            j = k + 1,
            u = unit(k)
        ));
    }
    for k in 0..2 {
        summary.push_str(&format!(
            ", max |f{j} - f{j}_rigid| {:e} {u}",
            fm.difference[k],
            j = k + 1,
            u = unit(k)
        ));
    }
    if let Some(extra) = &extra {
        summary.push_str(extra);
    }
    // The model-validity warning of `simulate` (InverseOutcome::max_link2_rate).
    if let Some(last) = o.rows.last() {
        if let Some(w) = flexlink::simulate::spin_softening_warning(&m, o.max_link2_rate, last.q) {
            eprintln!("flexlink: warning: {}: {w}", s.source);
        }
    }
    if output.is_some() {
        println!("{summary}");
    } else {
        eprintln!("{summary}");
    }
    if let Some(dir) = plots {
        let jn = |k: usize| {
            if m.is_revolute(k) {
                format!("θ{} (rad)", k + 1)
            } else {
                format!("d{} (m)", k + 1)
            }
        };
        let fnm = |k: usize| {
            let sym = if m.is_revolute(k) { "τ" } else { "F" };
            format!("{sym}{} ({})", k + 1, unit(k))
        };
        flexlink::output::plots::inverse_figures(&o.rows, [&jn(0), &jn(1), &fnm(0), &fnm(1)], dir)?;
    }
    if let Some(e) = o.failure {
        return Err(anyhow!(
            "{}: {e} ({} of {} steps written)",
            s.source,
            o.rows.len().saturating_sub(1),
            sv.steps
        ));
    }
    Ok(())
}

fn sweep(
    scene: &Path,
    output: Option<&Path>,
    plot: Option<&Path>,
    shard: Option<&str>,
) -> Result<()> {
    use flexlink::sweep;
    let s = Scene::from_file(scene)?;
    let shard = match shard {
        Some(t) => sweep::parse_shard(t)?,
        None => (1, 1),
    };
    let plan = sweep::default_plan(&s)?;
    // Progress lines only on a terminal (SPEC §4: progress hides itself otherwise).
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let rows = sweep::sweep(&s, &plan, shard, &mut |done, total, r| {
        if !tty {
            return;
        }
        eprintln!(
            "flexlink: sweep {done}/{total}: {} m = {} n = {}: {:.3} s{}",
            r.setting.method.name(),
            r.setting.steps,
            r.setting.elements,
            r.wall_s,
            if r.stop.is_empty() {
                String::new()
            } else {
                format!(", stopped at t = {} s ({})", r.t_stop, r.stop)
            }
        )
    })?;
    let csv = sweep::to_csv(&rows);
    write_out(output, &csv)?;
    if let Some(p) = plot {
        let title = format!("error against run time: {}", s.source);
        sweep::plot::write(&sweep::plot::points(&csv), &title, p)?;
    }
    Ok(())
}

fn merge(output: &Path, inputs: &[PathBuf], plot: Option<&Path>) -> Result<()> {
    let mut texts = vec![];
    for p in inputs {
        let t =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        texts.push((p.display().to_string(), t));
    }
    let csv = flexlink::sweep::merge(&texts)?;
    write_out(Some(output), &csv)?;
    if let Some(p) = plot {
        let title = format!("error against run time: {}", output.display());
        flexlink::sweep::plot::write(&flexlink::sweep::plot::points(&csv), &title, p)?;
    }
    Ok(())
}

fn suite(dir: &Path) -> Result<()> {
    let cases = flexlink::suite::cases(dir)
        .with_context(|| format!("cannot read the suite directory {}", dir.display()))?;
    if cases.is_empty() {
        return Err(anyhow!("{}: no scene files (*.toml)", dir.display()));
    }
    let mut all = vec![];
    for c in &cases {
        all.extend(flexlink::suite::run_case(c));
    }
    print!("{}", flexlink::suite::table(&all));
    Ok(())
}

/// The paper's algorithm's self-check: its forces replayed with the substeps doubled
/// (`flexlink::inverse::replay`); the summary's extra field, and a warning on stderr when the
/// replay disagrees by more than `replay::SELF_CHECK_WARNING` of the reach.
fn bisection_self_check(
    s: &Scene,
    m: &flexlink::model::Model,
    o: &flexlink::inverse::InverseOutcome,
    traj: &flexlink::trajectory::Trajectory,
    settings: &flexlink::inverse::bisection::Settings,
    method: flexlink::integrate::Method,
) -> String {
    use flexlink::inverse::replay;
    let reach = (m.geometry.l1 + m.geometry.l2).max(1.0);
    let d = replay::refined_difference(m, o, traj, settings, method).map_err(|e| e.to_string());
    let shown = report_self_check(
        s,
        d,
        reach,
        "the run",
        "the rows are not what the forces do to that accuracy; raise solver.substeps",
    );
    format!(
        ", {} substeps per grid step, refined replay difference (substeps x{}) {shown}",
        settings.substeps,
        replay::REFINE
    )
}

/// The self-check's summary value ("{d} m" or "failed"), with a one-line warning on stderr when
/// the refined replay differs from `what` by more than `replay::SELF_CHECK_WARNING` of `reach`
/// (then naming the `consequence`), or failed.
fn report_self_check(
    s: &Scene,
    d: std::result::Result<f64, String>,
    reach: f64,
    what: &str,
    consequence: &str,
) -> String {
    use flexlink::inverse::replay::{REFINE, SELF_CHECK_WARNING};
    match d {
        Ok(d) => {
            if d > SELF_CHECK_WARNING * reach {
                eprintln!(
                    "flexlink: warning: {}: the refined replay (substeps x{REFINE}) differs from {what} by {d:e} m at the tip: {consequence}",
                    s.source
                );
            }
            format!("{d:e} m")
        }
        Err(e) => {
            let why = if e.is_empty() {
                String::new()
            } else {
                format!(": {e}")
            };
            eprintln!(
                "flexlink: warning: {}: the refined replay (substeps x{REFINE}) failed{why}",
                s.source
            );
            "failed".to_string()
        }
    }
}

/// `--solver horizon`: the whole-horizon inverse; returns its rows and the summary's extra
/// fields, writes `--pre`, and warns on stderr when the refined replay disagrees.
fn horizon(
    s: &Scene,
    m: &Model,
    traj: &flexlink::trajectory::Trajectory,
    sv: &flexlink::scene::Solver,
    pre: Option<&Path>,
) -> Result<(flexlink::inverse::InverseOutcome, String)> {
    use flexlink::inverse::horizon;
    let settings = flexlink::run::horizon_settings(s, m, sv.steps)?;
    let substeps = settings.substeps;
    let cap = horizon::iteration_bound(&settings);
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(cap as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} iterations {elapsed} {msg}")
    {
        bar.set_style(style);
    }
    let h = horizon::solve(m, traj, settings, &mut |k, cost| {
        bar.set_position(k as u64);
        bar.set_message(format!("cost {cost:.3e} m^2"));
    });
    bar.finish_and_clear();
    let reach = m.geometry.l1 + m.geometry.l2;
    let after = h
        .inverse
        .rows
        .iter()
        .filter(|r| r.t >= 0.5)
        .map(|r| r.tip_error)
        .fold(0.0, f64::max);
    let wmax = h
        .inverse
        .rows
        .iter()
        .map(|r| r.w_tip.abs())
        .fold(0.0, f64::max);
    let refined = report_self_check(
        s,
        h.refined_difference.ok_or_else(String::new),
        reach,
        "the solver's run",
        "the forces rely on integration error; raise solver.horizon_substeps",
    );
    let mut extra = format!(
        ", solver horizon: {} ({} iterations, {} of them in the coarse phase at {} substeps, {} runs), forces computed with {substeps} substeps per grid step (replay: flexlink simulate SCENE --forces OUT.csv --substeps {substeps}), cost {:e} -> {:e} m^2, max tip error after 0.5 s {:e} m, max |w_tip| {:e} m, refined replay difference (substeps x{}) {}",
        h.stop.name(),
        h.iterations,
        h.coarse_iterations,
        substeps.div_ceil(horizon::COARSEN),
        h.rollouts,
        h.costs.first().copied().unwrap_or(f64::NAN),
        h.costs.last().copied().unwrap_or(f64::NAN),
        after,
        wmax,
        horizon::REFINE,
        refined
    );
    if let Some((c, f)) = h.coarse_transfer {
        extra.push_str(&format!(
            ", coarse phase cost {c:e} m^2 at {} substeps, its forces {f:e} m^2 at {substeps}",
            substeps.div_ceil(horizon::COARSEN)
        ));
    }
    if !h.pre.is_empty() {
        let fmax = |k: usize| h.pre.iter().map(|(_, f)| f[k].abs()).fold(0.0, f64::max);
        extra.push_str(&format!(
            ", pre-actuation {} steps from t = {} s (max |f1| {:e}, max |f2| {:e})",
            h.pre.len(),
            h.pre[0].0 - sv.duration / sv.steps as f64,
            fmax(0),
            fmax(1)
        ));
    }
    if let Some(p) = pre {
        let mut csv = String::from("t,f1,f2\n");
        for (t, f) in &h.pre {
            csv.push_str(&format!("{t},{},{}\n", f[0], f[1]));
        }
        std::fs::write(p, csv).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok((h.inverse, extra))
}

fn run(cli: Cli) -> Result<()> {
    match &cli.command {
        Command::Simulate { output, .. } | Command::Rigid { output, .. } => {
            check_outputs(&[output.as_deref()])?
        }
        Command::Inverse { output, pre, .. } => {
            check_outputs(&[output.as_deref(), pre.as_deref()])?
        }
        Command::Sweep { output, plot, .. } => {
            check_outputs(&[output.as_deref(), plot.as_deref()])?
        }
        Command::Merge { output, plot, .. } => check_outputs(&[Some(output), plot.as_deref()])?,
        _ => {}
    }
    match cli.command {
        Command::Check { scene, json } => {
            let (s, m) = load(&scene)?;
            let r = check::report(&s, &m);
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                print!("{}", r.to_text());
            }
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
            let start = match (&s.trajectory, &s.initial) {
                (Some(t), _) => {
                    let (p, _, _) = t.derivatives(0.0);
                    inverse_kinematics(&m.geometry, s.joints.branch, 0.0, p)
                        .map_err(|e| anyhow!("{}: trajectory start: {e}", s.source))?
                }
                (None, Some(i)) => i.q,
                (None, None) => [0.0, 0.0],
            };
            let (q1, q2) = (q1.unwrap_or(start[0]), q2.unwrap_or(start[1]));
            let w = natural_frequencies(&m, q1, q2).map_err(|e| anyhow!("{}: {e}", s.source))?;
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
            simulate(
                &scene,
                forces.as_deref(),
                interp == "linear",
                substeps,
                output.as_deref(),
            )?;
        }
        Command::Inverse {
            scene,
            output,
            plots,
            solver,
            pre,
        } => {
            inverse(
                &scene,
                output.as_deref(),
                plots.as_deref(),
                &solver,
                pre.as_deref(),
            )?;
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
        } => sweep(&scene, output.as_deref(), plot.as_deref(), shard.as_deref())?,
        Command::Merge {
            output,
            inputs,
            plot,
        } => merge(&output, &inputs, plot.as_deref())?,
        Command::Suite { dir } => suite(&dir)?,
        Command::Rigid { scene, output } => {
            let (s, m) = load(&scene)?;
            let traj = s.trajectory.as_ref().ok_or_else(|| {
                anyhow!(
                    "{}: `flexlink rigid` needs a [trajectory] section",
                    s.source
                )
            })?;
            let solver = s.solver.as_ref().ok_or_else(|| {
                anyhow!("{}: `flexlink rigid` needs a [solver] section", s.source)
            })?;
            let rows = rigid_trajectory(
                &m.rigid(),
                traj,
                s.joints.branch,
                solver.duration,
                solver.steps,
            )
            .map_err(|e| anyhow!("{}: {e}", s.source))?;
            let mut csv = String::from("t,q1,q2,q1d,q2d,q1dd,q2dd,f1,f2\n");
            for r in rows {
                let st = r.state;
                csv.push_str(&format!(
                    "{},{},{},{},{},{},{},{},{}\n",
                    r.t, st.q[0], st.q[1], st.qd[0], st.qd[1], st.qdd[0], st.qdd[1], r.f[0], r.f[1]
                ));
            }
            write_out(output.as_deref(), &csv)?;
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
