//! The hub-aligned link 2 (`link2.hub = "aligned"`, `model::aligned`) in motion: the joint
//! work equals the change of energy plus the damping dissipation with no hub term, and runs with
//! hub motion converge at second order in the step, tip and joint forces alike. References: the
//! energy theorem of the semi-discrete Lagrangian model, and a step-halving study.

#[path = "../common/mod.rs"]
mod common;

mod assumed_modes;
mod damping;

use flexlink::expr::Expr;
use flexlink::integrate::Method;
use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::robot::Configuration;
use flexlink::simulate::{Grid, JointDrive, Outcome, Simulation};

fn ex(s: &str) -> Expr {
    Expr::parse(s).unwrap()
}

/// C_RP's robot (Table 2: link 2 of 0.8 m, EI = 0.004 N·m², payload 0.02 kg, n = 5), hub-aligned,
/// damped as the paper's or not.
fn crp(damped: bool) -> Model {
    let g = Geometry {
        configuration: Configuration::RP,
        l1: 0.2,
        l2: 0.8,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let d = damped.then_some(Rayleigh {
        alpha: 0.005,
        beta: 0.007,
        joints: true,
    });
    Model::new(g, 5, 0.226, 0.0785, 0.004, Some(0.02), d, None).with_hub_aligned()
}

/// d2 sweeps between 0.05 and 0.75 m, across every node position of the paper's mesh
/// (le = 0.16 m), while joint 1 turns.
fn sweep() -> JointDrive {
    JointDrive::Motion([ex("0.5*sin(t)"), ex("0.4 + 0.35*sin(2*t)")])
}

fn run(model: &Model, drive: &JointDrive, steps: usize, substeps: usize) -> Outcome {
    run_with(model, drive, steps, substeps, 0.9)
}

fn run_with(
    model: &Model,
    drive: &JointDrive,
    steps: usize,
    substeps: usize,
    rho_inf: f64,
) -> Outcome {
    let mut st = Method::GeneralizedAlpha { rho_inf }.stepper();
    let grid = Grid {
        duration: 4.0,
        steps,
        substeps,
        before: 0,
        after: 0,
        control: None,
    };
    let o = Simulation::new(model, drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {});
    assert!(o.failure.is_none(), "{:?}", o.failure);
    o
}

/// (E_end − E_0) − (W − D): the energy balance's residual \[J\] (no hub work term).
fn balance_error(o: &Outcome) -> f64 {
    let e0 = o.rows[0].energy;
    let e1 = o.rows.last().unwrap().energy;
    (e1 - e0) - (o.work - o.dissipation)
}

/// Nothing is captured or released while d2 stays above d_min, no hub work is booked, and the
/// energy balance closes at (at least) second order in the step, undamped and damped. With
/// ρ∞ = 1 (no algorithmic dissipation): the balance is that of the semi-discrete model itself.
/// With ρ∞ < 1 the integrator also removes the energy of the unresolved stiff modes (the free
/// part's top modes reach ~1e5 rad/s at d2 = 0.05 m, and the sliding excites them): C_RP's sweep
/// at ρ∞ = 0.9 leaves 4.4e-5, 3.3e-5, 2.6e-6, 1.9e-7 J at K = 2, 8, 32, 128 of a work of 0.019 J,
/// against 1.1e-4, 4.5e-8, 2.8e-9, 1.7e-10 J at ρ∞ = 1.
#[test]
fn energy_balance_closes_without_hub_work() {
    for damped in [false, true] {
        let m = crp(damped);
        let mut errs = vec![];
        let mut scale = 0.0f64;
        for substeps in [4, 8, 16] {
            let o = run_with(&m, &sweep(), 400, substeps, 1.0);
            assert!(o.events.is_empty(), "{:?}", o.events);
            assert_eq!(o.hub_work, 0.0);
            scale = scale.max(o.work.abs()).max(o.dissipation.abs());
            errs.push(balance_error(&o).abs());
        }
        eprintln!("damped {damped}: balance errors {errs:?} J (work scale {scale:e} J)");
        assert!(errs[2] < 1e-4 * scale, "{errs:?} vs {scale}");
        assert!(
            errs[0] / errs[1] >= 3.0 && errs[1] / errs[2] >= 3.0,
            "{errs:?}"
        );
    }
}

/// Second order in fixed steps with the hub moving: the tip deflection, the tip position and
/// both prescribed-motion joint forces at K = 2, 4, 8, 16 substeps against K = 128, each error
/// falling by at least 3 per halving of the step (order 2 gives 4).
#[test]
fn hub_motion_converges_at_second_order() {
    let m = crp(true);
    let reference = run(&m, &sweep(), 400, 128);
    type Quantity = fn(&flexlink::simulate::Row) -> f64;
    let quantities: [(&str, Quantity); 4] = [
        ("w_tip", |r| r.w_tip),
        ("tip_y", |r| r.tip[1]),
        ("f1", |r| r.f[0]),
        ("f2", |r| r.f[1]),
    ];
    let runs: Vec<Outcome> = [2, 4, 8, 16]
        .iter()
        .map(|&k| run(&m, &sweep(), 400, k))
        .collect();
    for (name, get) in quantities {
        let errs: Vec<f64> = runs
            .iter()
            .map(|o| {
                o.rows
                    .iter()
                    .zip(&reference.rows)
                    .skip(1)
                    .map(|(a, b)| (get(a) - get(b)).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let ratios: Vec<f64> = errs.windows(2).map(|w| w[0] / w[1]).collect();
        eprintln!("{name}: errors {errs:?}, ratios {ratios:?}");
        assert!(ratios.iter().all(|&r| r >= 3.0), "{name}: {errs:?}");
    }
}

/// The configurational (Eshelby-like) force of a rod sliding through a frictionless sleeve:
/// with the free part bent, the strain energy pushes the rod out of the hub with ½·EI·κ(0)², κ(0)
/// the curvature at the sleeve's exit (Bigoni, Dal Corso, Bosi & Misseroni 2015, Proc. R. Soc.
/// A 471, "Eshelby-like forces acting on elastic structures"). The hub-aligned model carries it
/// in the d2 row of ∂P/∂Q: at the exact static shape of a cantilever of length d under a tip load
/// F (a cubic, which the Hermite elements represent exactly), ∂P/∂d2 = −½·F²·d²/EI, to
/// rounding, for any n and d. (The paper's node clamp has no such force: its P does not depend
/// on d2.)
#[test]
fn strain_energy_pushes_the_rod_out_with_the_eshelby_force() {
    let (ei, f) = (0.004, 0.02);
    for n in [1, 3, 5] {
        let m = crp(false);
        let m = Model::new(
            m.geometry.clone(),
            n,
            0.226,
            0.0785,
            ei,
            Some(0.02),
            None,
            None,
        )
        .with_hub_aligned();
        for d in [0.05, 0.33, 0.71] {
            let mut q = vec![0.3, d];
            for k in 0..=n {
                let xi = k as f64 * d / n as f64;
                q.push(f * xi * xi * (3.0 * d - xi) / (6.0 * ei));
                q.push(f * xi * (2.0 * d - xi) / (2.0 * ei));
            }
            let force = m.elastic_force(&q);
            let kappa = f * d / ei;
            let want = -0.5 * ei * kappa * kappa;
            assert!(
                (force[1] - want).abs() <= 1e-12 * want.abs(),
                "n = {n}, d = {d}: {} vs {want}",
                force[1]
            );
        }
    }
}

/// Convergence in the mesh with the hub moving (the review's RP robot: link 2 of 1 m,
/// EI = 2 N·m², payload 0.1 kg, d2 between 0.2 and 0.6 m, 16 fixed substeps): the tip
/// deflection at n = 4, 8, 16 against n = 32 falls by at least 8 per halving of the element
/// (order ≥ 3; the Hermite elements give 3.3–4.1 here), from 0.08 % of the peak deflection at
/// n = 4. The paper's node clamp on the same run does not converge (`examples/hub_mesh_study`:
/// 331, 190, 39, 67 % of the peak at n = 4, 8, 16, 32 against n = 64).
#[test]
fn aligned_mesh_converges_at_high_order() {
    let g = Geometry {
        configuration: Configuration::RP,
        l1: 0.2,
        l2: 1.0,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let drive = JointDrive::Motion([ex("0.5*sin(t)"), ex("0.4 + 0.2*sin(2*t)")]);
    let tip = |n: usize| -> Vec<f64> {
        let m = Model::new(g.clone(), n, 0.2, 0.5, 2.0, Some(0.1), None, None).with_hub_aligned();
        run(&m, &drive, 400, 16)
            .rows
            .iter()
            .map(|r| r.w_tip)
            .collect()
    };
    let reference = tip(32);
    let peak = reference.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let errs: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| {
            tip(n)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / peak
        })
        .collect();
    eprintln!("relative tip errors at n = 4, 8, 16: {errs:?}");
    assert!(errs[0] < 2e-3, "{errs:?}");
    assert!(
        errs[0] / errs[1] >= 8.0 && errs[1] / errs[2] >= 8.0,
        "{errs:?}"
    );
}

/// Every inverse solver runs on the hub-aligned link 2 (golden/scenes/crp_aligned.toml over its
/// first second): the whole-horizon solver tracks the path to 0.1 mm, the paper's algorithm
/// runs until it diverges, as it does with the node clamp, and stops with its one-line
/// diagnostic (the stable inverse: `tests/inverse/stable.rs`).
#[test]
#[ignore = "about 10 s; tools/test.sh stage 2"]
fn every_inverse_solver_runs_on_the_aligned_hub() {
    let text = std::fs::read_to_string(common::golden("crp_aligned.toml"))
        .unwrap()
        .replace("duration = 6.0", "duration = 1.0")
        .replace("steps = 600", "steps = 100");
    let scene = common::temp_text("crp_aligned_1s.toml", &text);
    let out = common::temp_file("crp_aligned_1s.csv");
    let o = common::bin()
        .args(["inverse", "--json", "--solver", "horizon"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = common::summary_json(&String::from_utf8(o.stdout).unwrap());
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 1e-4,
        "{summary}"
    );
    let o = common::bin()
        .args(["inverse", "--solver", "bisection"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let last = err.lines().last().unwrap_or("");
    assert!(
        o.status.success() || last.starts_with("flexlink: error: ") && last.contains("diverged"),
        "{err}"
    );
}
