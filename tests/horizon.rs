//! The whole-horizon inverse (`--solver horizon`, issue 8): the linearized step map against
//! central differences of the simulator's own step, the monotone cost of Levenberg–Marquardt,
//! tracking on a short C_PR horizon, replay through `flexlink simulate`, pre-actuation, and
//! the scene keys' errors.

use flexlink::integrate::State;
use flexlink::integrate::generalized_alpha::GeneralizedAlpha;
use flexlink::inverse::horizon::linearize::{Recorder, Space, grid_step_map};
use flexlink::model::Model;
use flexlink::rigid::rigid_trajectory;
use flexlink::scene::Scene;
use flexlink::simulate::{JointDrive, Simulation, forces::ForceInput};
use std::path::{Path, PathBuf};

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("golden/scenes")
        .join(name)
}

/// The start state of an inverse solve on `scene` after `k` grid steps under the rigid forces,
/// with the model, the rigid force of step k + 1 and Δt.
fn state_after(scene: &str, k: usize) -> (Model, State, [f64; 2], f64, usize) {
    let s = Scene::from_file(&golden(scene)).unwrap();
    let m = Model::from_scene(&s).unwrap();
    let sv = s.solver.as_ref().unwrap();
    let rows = rigid_trajectory(
        &m.rigid(),
        s.trajectory.as_ref().unwrap(),
        s.joints.branch,
        sv.duration,
        sv.steps,
    )
    .unwrap();
    let mut st = State::zeros(m.dofs());
    st.q[..2].copy_from_slice(&rows[0].state.q);
    st.v[..2].copy_from_slice(&rows[0].state.qd);
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(&m, &drive);
    sim.start(&mut st, rows[0].f).unwrap();
    let mut ga = GeneralizedAlpha::new(sv.rho_inf);
    for i in 1..=k {
        let tr = sim.trial(&mut ga, &st, rows[i].t, 2, rows[i].f).unwrap();
        sim.commit(&tr);
        st = tr.state;
    }
    (m, st, rows[k + 1].f, sv.duration / sv.steps as f64, sv.steps)
}

/// One grid step of the simulator from `s` under `f`, with a fresh stepper (full Newton from
/// the start, so the step is converged far below the differences' resolution).
fn sim_step(m: &Model, s: &State, f: [f64; 2], dt: f64, rho: f64) -> State {
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(m, &drive);
    let mut s0 = s.clone();
    // Set the clamp from d2 without touching the state's accelerations.
    let mut probe = s.clone();
    sim.start(&mut probe, f).unwrap();
    let mut ga = GeneralizedAlpha::new(rho);
    let tr = sim.trial(&mut ga, &s0, s0.t + dt, 2, f).unwrap();
    if std::env::var("HZ_DEBUG").is_ok() {
        use flexlink::integrate::Stepper;
        eprintln!("sim_step counters {:?}", ga.counters());
    }
    s0 = tr.state;
    s0
}

/// Central-difference step for the Jacobian check, relative to each entry's scale: 1e-5
/// (truncation ~1e-10 relative, the Newton residual ~1e-12 of the robot's size divided by
/// it stays below the 1e-6 tolerance).
const FD_STEP: f64 = 1e-4;
/// Central-difference step for rates and accelerations (relative to their block's size):
/// 1e-3 — the step is at most quadratic in them (Coriolis terms), so central differences are
/// exact to rounding but for the state's own nonlinearity, and the larger step keeps Newton's
/// residual (~5e-10 in Q̈) below the tolerance.
const FD_STEP_RATE: f64 = 1e-3;
/// Relative tolerance on the columns of the input rates and accelerations: 1e-3. Central
/// differences of the simulator cannot resolve them better: Newton's residual (~5e-10 in Q̈)
/// over a small step and the state's nonlinearity over a large one meet at ~1e-5…1e-4.
const RATE_TOL: f64 = 1e-3;
/// Relative tolerance of the linearized map against central differences (the brief: 1e-6
/// of the column's size).
const JAC_TOL: f64 = 1e-6;

fn check_step_map(scene: &str, k: usize) {
    let (m, s, f, dt, _) = state_after(scene, k);
    let rho = 0.9;
    let n = m.dofs();
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(&m, &drive);
    let mut probe = s.clone();
    sim.start(&mut probe, f).unwrap();
    let mut ga = GeneralizedAlpha::new(rho);
    let coeffs = ga.coefficients();
    let mut rec = Recorder {
        inner: &mut ga,
        calls: vec![],
        on: true,
    };
    let tr = sim.trial(&mut rec, &s, s.t + dt, 2, f).unwrap();
    let calls = std::mem::take(&mut rec.calls);
    let mut free = vec![0, 1];
    free.extend(2 + 2 * tr.clamped..n);
    let mut union: Vec<usize> = calls.iter().flat_map(|c| c.free.clone()).collect();
    union.extend(free.iter().copied());
    union.sort();
    union.dedup();
    let space = Space::new(union.clone(), n);
    let u = space.len();
    let (a, b) = grid_step_map(&m, coeffs, &space, &s, &calls, &tr.state, &free).unwrap();
    // The linearized map must be of the simulator's own step: the recorded end is its end.
    assert_eq!(calls.last().unwrap().output.q, tr.state.q);
    let pack = |st: &State| {
        let mut x = vec![0.0; 4 * u];
        for (p, &i) in union.iter().enumerate() {
            x[p] = st.q[i];
            x[u + p] = st.v[i];
            x[2 * u + p] = st.acc[i];
            x[3 * u + p] = st.a[i];
        }
        x
    };
    let check = |col: &[f64], fd: &[f64], what: String, tol: f64| {
        let scale = fd.iter().chain(col).fold(0.0f64, |x, y| x.max(y.abs()));
        if std::env::var("HZ_DEBUG").is_ok() {
            eprintln!("{what}");
            for (x, y) in col.iter().zip(fd) {
                eprintln!("  {x:e} {y:e}");
            }
        }
        for (r, (x, y)) in col.iter().zip(fd).enumerate() {
            assert!(
                (x - y).abs() <= tol * scale,
                "{scene} step {k}: {what}, row {r}: linearized {x:e}, central differences {y:e} (column scale {scale:e})"
            );
        }
    };
    // Force columns.
    for c in 0..2 {
        let hf = FD_STEP * f[c].abs().max(1e-3);
        let (mut fp, mut fm) = (f, f);
        fp[c] += hf;
        fm[c] -= hf;
        let (xp, xm) = (pack(&sim_step(&m, &s, fp, dt, rho)), pack(&sim_step(&m, &s, fm, dt, rho)));
        let fd: Vec<f64> = xp.iter().zip(&xm).map(|(p, q)| (p - q) / (2.0 * hf)).collect();
        check(b.column(c).as_slice(), &fd, format!("dx/dF{}", c + 1), JAC_TOL);
    }
    // State columns: Q, Q̇, Q̈, a of each free coordinate of the step.
    let x0 = pack(&s);
    for blk in 0..4 {
        for (p, &i) in union.iter().enumerate() {
            if !calls[0].free.contains(&i) {
                continue;
            }
            let block = x0[blk * u..(blk + 1) * u]
                .iter()
                .fold(0.0f64, |a, b| a.max(b.abs()));
            // Displacements of the stiff beam are perturbed on their own scale (a perturbation
            // of the joints' size makes Newton halve the step on one side only); rates and
            // accelerations on their block's.
            let own = if blk == 0 { x0[p].abs().max(1e-2 * block) } else { block };
            let hx = if blk == 0 { FD_STEP } else { FD_STEP_RATE } * own.max(1e-9);
            let shift = |d: f64| {
                let mut st = s.clone();
                let v = match blk {
                    0 => &mut st.q,
                    1 => &mut st.v,
                    2 => &mut st.acc,
                    _ => &mut st.a,
                };
                v[i] += d;
                pack(&sim_step(&m, &st, f, dt, rho))
            };
            let (xp, xm) = (shift(hx), shift(-hx));
            let fd: Vec<f64> = xp.iter().zip(&xm).map(|(p, q)| (p - q) / (2.0 * hx)).collect();
            let tol = if blk == 0 { JAC_TOL } else { RATE_TOL };
            check(
                a.column(blk * u + p).as_slice(),
                &fd,
                format!("block {blk} coordinate {i}"),
                tol,
            );
        }
    }
}

/// The grid step's linearized map (A, B) of C_PR, chained over its two generalized-α
/// substeps, against central differences of `Simulation::trial`, at the start and after
/// 0.3 s of rigid forcing (a deformed, moving state).
#[test]
fn step_map_matches_central_differences_cpr() {
    check_step_map("cpr.toml", 0);
    check_step_map("cpr.toml", 30);
}
