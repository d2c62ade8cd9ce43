//! Criterion benchmarks of forward dynamics (issue "forward dynamics"): one implicit step of
//! C_PR (n = 5), one substep of a C_PR forward run (n = 5, 1 ms substeps), the
//! 2 000-step run of a 6-element RR arm (1 ms step), the 3 000-step spin-up with 10 elements
//! and geometric stiffening.

use criterion::{Criterion, criterion_group, criterion_main};
use flexlink::expr::Expr;
use flexlink::integrate::{Method, State, StepContext};
use flexlink::model::Model;
use flexlink::scene::Scene;
use flexlink::simulate::forces::ForceInput;
use flexlink::simulate::{Grid, JointDrive, Simulation};
use flexlink::trajectory::Drive;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

fn scene(name: &str) -> (Scene, Model) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("golden/scenes")
        .join(name);
    let s = Scene::from_file(&p).unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    (s, m)
}

fn forward(c: &mut Criterion) {
    // One implicit step of C_PR from a deflected, moving state (Newton matrix reused, as in a run).
    let (_, m) = scene("cpr.toml");
    let n = m.dofs();
    let mut s = State::zeros(n);
    s.q[1] = 0.7;
    s.v[..2].copy_from_slice(&[0.3, -0.2]);
    let free: Vec<usize> = [0usize, 1].into_iter().chain(4..n).collect();
    m.solve_accelerations(&s.q.clone(), &s.v.clone(), &mut s.acc, [0.01, 0.001], &free)
        .unwrap();
    s.a = s.acc.clone();
    let fixed = |_t: f64| vec![(2usize, 0.0, 0.0, 0.0), (3, 0.0, 0.0, 0.0)];
    let force = |_t: f64| [0.01, 0.001];
    let ctx = StepContext {
        free: &free,
        fixed: &fixed,
        force: &force,
    };
    let mut st = Method::GeneralizedAlpha { rho_inf: 0.9 }.stepper();
    let first = st.step(&m, &s, 0.01, &ctx).unwrap();
    c.bench_function("implicit_step_cpr_n5", |b| {
        b.iter(|| st.step(&m, black_box(&first), 0.01, &ctx).unwrap())
    });

    // One substep of a whole C_PR forward run (the scene's open-loop rigid forces, 400 grid
    // steps of 10 ms, 10 substeps of 1 ms each), as `flexlink simulate --substeps 10` runs it:
    // the predictor, the Newton iterations, the matrix refreshes and the run's energy
    // bookkeeping, averaged over the run. Timed per substep: each sample runs whole runs and
    // divides.
    let (s_cpr, m_cpr) = scene("cpr.toml");
    let drive_cpr = flexlink::run::setup::forward_drive(&s_cpr, &m_cpr).unwrap();
    let sv = s_cpr.solver.clone().unwrap();
    let method = Method::from_settings(&sv.integration);
    let per_run = (sv.steps * 10) as u64;
    c.bench_function("implicit_substep_cpr_run_n5", |b| {
        b.iter_custom(|iters| {
            let runs = iters.div_ceil(per_run).max(1);
            let start = Instant::now();
            for _ in 0..runs {
                let run =
                    flexlink::run::setup::forward(&s_cpr, &m_cpr, &drive_cpr, method, sv.steps, 10);
                let (o, _) = run.unwrap();
                assert!(o.failure.is_none());
                black_box(o);
            }
            let per = start.elapsed().as_secs_f64() / (runs * per_run) as f64;
            Duration::from_secs_f64(per * iters as f64)
        })
    });

    // 2 000 steps of 1 ms, a 6-element RR arm under joint torques.
    let text = "configuration = \"RR\"\n[link1]\nlength = 0.5\nmass = 0.5\n[link2]\nlength = 0.6\nmass_per_length = 0.3\nyoungs_modulus = 7e10\nsecond_moment = 1e-11\nelements = 6\n[payload]\nmass = 0.05\n[damping]\nalpha = 0.01\nbeta = 1e-4\n[solver]\nduration = 2.0\nsteps = 2000\n";
    let s_rr = Scene::from_str(text, "rr6").unwrap();
    let m_rr = Model::from_robot(&s_rr.robot).unwrap();
    let drive = JointDrive::Forces(ForceInput::Expr([
        Expr::parse("0.2*sin(2*t)").unwrap(),
        Expr::parse("-0.05*sin(3*t)^2").unwrap(),
    ]));
    let grid = Grid {
        duration: 2.0,
        steps: 2000,
        substeps: 1,
        control: None,
        before: 0,
        after: 0,
    };
    let mut g = c.benchmark_group("forward_runs");
    g.sample_size(20);
    g.bench_function("rr_6_elements_2000_steps", |b| {
        b.iter(|| {
            let mut st = Method::GeneralizedAlpha { rho_inf: 0.9 }.stepper();
            Simulation::new(&m_rr, &drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {})
        })
    });

    // The 3 000-step spin-up, 10 elements, geometric stiffening on.
    let (s_sp, m_sp) = scene("forward/spinup.toml");
    let Some(Drive::Motion { q1, q2 }) = &s_sp.drive else {
        panic!("spin-up is a motion drive")
    };
    let drive_sp = JointDrive::Motion([q1.clone(), q2.clone()]);
    let grid_sp = Grid {
        duration: 15.0,
        steps: 3000,
        substeps: 1,
        control: None,
        before: 0,
        after: 0,
    };
    g.bench_function("spinup_10_elements_3000_steps", |b| {
        b.iter(|| {
            let mut st = Method::GeneralizedAlpha { rho_inf: 0.9 }.stepper();
            Simulation::new(&m_sp, &drive_sp).run(
                st.as_mut(),
                grid_sp,
                [0.0; 2],
                [0.0; 2],
                &mut |_| {},
            )
        })
    });
    g.finish();
}

criterion_group!(benches, forward);
criterion_main!(benches);
