//! Criterion benchmarks of the paper's inverse algorithm: its unit of work, forward
//! integrations of one grid step of C_PR (n = 5, Δt = 10 ms, the automatic 3 substeps) from
//! the state the first step of the algorithm starts from, as the bisection calls them; and the
//! whole solve of C_PR with the paper's algorithm, as `flexlink inverse` runs it (it diverges
//! at t = 0.04 s: the cost of those four steps, 248 forward integrations).

use criterion::{Criterion, criterion_group, criterion_main};
use flexlink::integrate::{Method, State, auto_substeps};
use flexlink::model::Model;
use flexlink::rigid::rigid_trajectory;
use flexlink::scene::Scene;
use flexlink::simulate::{JointDrive, Simulation, forces::ForceInput};
use std::path::Path;

fn inverse(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/scenes/cpr.toml");
    let s = Scene::from_file(&p).unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    let sv = s.solver.as_ref().unwrap();
    let rows = rigid_trajectory(
        &m.rigid(),
        s.trajectory.as_ref().unwrap(),
        s.robot.joints.branch,
        sv.duration,
        sv.steps,
    )
    .unwrap();
    let n = m.dofs();
    let mut st = State::zeros(n);
    st.q[..2].copy_from_slice(&rows[0].state.q);
    st.v[..2].copy_from_slice(&rows[0].state.qd);
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(&m, &drive);
    sim.start(&mut st, rows[0].f).unwrap();
    let k = auto_substeps(&m, rows[0].state.q, sv.duration / sv.steps as f64);
    let mut stepper = Method::from_settings(&sv.integration).stepper();
    // The bisection's pattern: successive trials from the same accepted state under forces
    // that differ (a bracket halving around F^r): eight per iteration, so the figure is eight
    // forward integrations. (Repeating one force would let the warm start make every trial
    // one Newton iteration.)
    let f = rows[1].f;
    let forces: Vec<[f64; 2]> = (0..8)
        .map(|i| {
            let s = 1.0 + 0.5f64.powi(i) * if i % 2 == 0 { 1.0 } else { -1.0 };
            [f[0] * s, f[1] * s]
        })
        .collect();
    // Each round shifts the whole pattern by 1 %, so no trial repeats an earlier force exactly
    // (the warm start would make a repeat a one-iteration trial).
    let mut round = 0u32;
    c.bench_function("forward_integration_cpr_one_grid_step_x8", |b| {
        b.iter(|| {
            round += 1;
            let g = 1.0 + 0.01 * f64::from(round % 64);
            for &fi in &forces {
                sim.trial(stepper.as_mut(), &st, rows[1].t, k, [fi[0] * g, fi[1] * g])
                    .unwrap();
            }
        })
    });

    let mut g = c.benchmark_group("inverse_solve");
    g.sample_size(10);
    // (the horizon and stable solvers have their own groups below)
    for &solver in flexlink::run::InverseSolver::ALL.iter().filter(|&&s| {
        s != flexlink::run::InverseSolver::Horizon && s != flexlink::run::InverseSolver::Stable
    }) {
        g.bench_function(format!("cpr_{}", solver.name()), |b| {
            b.iter(|| {
                flexlink::run::inverse(&s, &m, solver, sv.steps, sv.bisection.epsilon).unwrap()
            })
        });
    }
    g.finish();
}

/// The whole-horizon inverse on C_PR at its own settings (m = 400, T = 4 s; λ, the reference,
/// the iteration cap and the horizon substeps at their defaults — 40 substeps, the coarse
/// phase at 10): one complete solve, with the refined-replay self-check (80 substeps).
fn horizon(c: &mut Criterion) {
    use flexlink::inverse::horizon::{
        DEFAULT_LAMBDA, DEFAULT_MAX_ITERATIONS, Regularization, Settings, default_substeps, solve,
    };
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/scenes/cpr.toml");
    let s = Scene::from_file(&p).unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    let sv = s.solver.as_ref().unwrap();
    let traj = s.trajectory.as_ref().unwrap();
    let q0 = flexlink::rigid::inverse_kinematics(
        &m.geometry,
        s.robot.joints.branch,
        0.0,
        traj.derivatives(0.0).0,
    )
    .unwrap();
    let settings = Settings {
        duration: sv.duration,
        steps: sv.steps,
        branch: s.robot.joints.branch,
        substeps: default_substeps(
            auto_substeps(&m, q0, sv.duration / sv.steps as f64),
            sv.duration / sv.steps as f64,
        ),
        rho_inf: sv.integration.rho_inf,
        lambda: DEFAULT_LAMBDA,
        regularization: Regularization::DEFAULT,
        pre_actuation: 0.0,
        pre_start: flexlink::inverse::horizon::PreStart::Rest,
        max_iterations: DEFAULT_MAX_ITERATIONS,
        continuation: flexlink::inverse::horizon::DEFAULT_CONTINUATION,
    };
    let mut g = c.benchmark_group("horizon");
    g.sample_size(10);
    g.bench_function("horizon_cpr_m400", |b| {
        b.iter(|| solve(&m, traj, settings, &mut |_, _| {}))
    });
    g.finish();
}

/// The stable inverse (`flexlink inverse`'s default) on Table 2's scenes, C_RP with the
/// hub-aligned link 2 and the project's RR and PP (m = 400 or 600, windows from the zeros,
/// default substeps): one complete solve with its self-check and the timed replay of its
/// forces. Each solve prints the method that answered and its cost in replays of its own
/// output, measured in the same run (issue target: ≤ 10, under 1 s on C_PR).
fn stable(c: &mut Criterion) {
    use flexlink::run::stable_settings;
    let mut g = c.benchmark_group("stable");
    g.sample_size(10);
    for name in ["cpr", "crp", "crp_aligned", "rr", "pp"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("golden/scenes/{name}.toml"));
        let s = Scene::from_file(&p).unwrap();
        let m = Model::from_robot(&s.robot).unwrap();
        let sv = s.solver.as_ref().unwrap();
        let traj = s.trajectory.as_ref().unwrap();
        let settings = stable_settings(&s, &m, sv.steps).unwrap();
        let o = flexlink::inverse::stable::solve(&m, traj, settings, &mut |_, _| {}).unwrap();
        eprintln!(
            "stable_{name}: {}, {} iterations, {} runs, cost {:.1} replays of its own output",
            o.method.name(),
            o.horizon.iterations,
            o.horizon.rollouts,
            o.replays
        );
        g.bench_function(format!("stable_{name}"), |b| {
            b.iter(|| flexlink::inverse::stable::solve(&m, traj, settings, &mut |_, _| {}))
        });
    }
    g.finish();
}

criterion_group!(benches, inverse, horizon, stable);
criterion_main!(benches);
