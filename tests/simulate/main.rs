//! Forward dynamics (paper eq. 2 integrated in time): energy balance, order of accuracy, free
//! vibration against `modes`, implicit against explicit, stiff beams, and the moving hub.
//! References: the energy theorem, a step-halving study, the eigenproblem solved here
//! independently, and a tight-tolerance explicit Dormand–Prince 5(4) run.

#![allow(clippy::needless_range_loop)] // index loops read as the formulas do

#[path = "../common/mod.rs"]
mod common;
mod control;

use common::golden;
use flexlink::expr::Expr;
use flexlink::integrate::explicit::Pair;
use flexlink::integrate::{Method, State};
use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::modes::natural_frequencies;
use flexlink::robot::Configuration;
use flexlink::simulate::forces::ForceInput;
use flexlink::simulate::{Grid, JointDrive, Outcome, Simulation};
use nalgebra::DMatrix;

fn ex(s: &str) -> Expr {
    Expr::parse(s).unwrap()
}

/// A 6-element RR arm (moderately flexible: first free-joint frequency ≈ 55 rad/s, highest
/// ≈ 7.7e3 rad/s), light stiffness-proportional damping β = 1e-4 s (its fastest decay rate
/// β·ω_max² ≈ 6e3 /s keeps the explicit reference affordable).
fn rr_arm(ei: f64, n: usize, damping: bool) -> Model {
    let g = Geometry {
        configuration: Configuration::RR,
        l1: 0.5,
        l2: 0.6,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let d = damping.then_some(Rayleigh {
        alpha: 0.01,
        beta: 1e-4,
        joints: true,
    });
    Model::new(g, n, 0.5, 0.3, ei, Some(0.05), d, None)
}

fn torques() -> JointDrive {
    JointDrive::Forces(ForceInput::Expr([
        ex("0.2*sin(2*t)"),
        ex("-0.05*sin(3*t)^2"),
    ]))
}

fn run(model: &Model, drive: &JointDrive, method: Method, t: f64, steps: usize) -> Outcome {
    let mut st = method.stepper();
    let grid = Grid {
        duration: t,
        steps,
        substeps: 1,
        control: None,
        before: 0,
        after: 0,
    };
    let o = Simulation::new(model, drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {});
    assert!(o.failure.is_none(), "{:?}", o.failure);
    o
}

fn reference() -> Method {
    Method::Explicit {
        pair: Pair::Dopri5,
        rtol: 1e-12,
        atol: 1e-14,
    }
}

fn ga(rho: f64) -> Method {
    Method::GeneralizedAlpha { rho_inf: rho }
}

fn balance_error(o: &Outcome) -> f64 {
    let e0 = o.rows[0].energy;
    let e1 = o.rows.last().unwrap().energy;
    (e1 - e0) - (o.work - o.dissipation - o.hub_work)
}

/// E(T) − E(0) = W − W_damping − W_hub, the error falling by ≈ 4 per halving of the step
/// (second order), on a torque-driven damped RR arm.
#[test]
fn energy_balance_converges_at_second_order() {
    let m = rr_arm(0.7, 6, true);
    // Steps coarse enough that the O(h²) error stays far above Newton's tolerance floor.
    let errs: Vec<f64> = [100, 200, 400, 800]
        .iter()
        .map(|&k| balance_error(&run(&m, &torques(), ga(0.9), 1.0, k)).abs())
        .collect();
    let scale = run(&m, &torques(), ga(0.9), 1.0, 100).work.abs();
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(ratio > 3.0 && ratio < 5.5, "ratio {ratio}: {errs:?}");
    }
    assert!(errs[3] < 1e-4 * scale, "{errs:?} vs work {scale}");
    eprintln!("energy balance errors at m = 100…800: {errs:?} (work {scale} J)");
}

/// On the explicit reference trajectory (accurate to 1e-12) the balance error is that of the
/// bookkeeping alone — trapezoidal power on the grid, O(h²): 1e-6 of the work at m = 1000.
#[test]
fn energy_balance_of_the_reference() {
    let m = rr_arm(0.7, 6, true);
    let o = run(&m, &torques(), reference(), 1.0, 1000);
    assert!(
        balance_error(&o).abs() < 1e-6 * o.work.abs(),
        "{}",
        balance_error(&o)
    );
}

/// Observed order of generalized-α from a step-halving study on a smooth case: ≈ 2.
#[test]
fn observed_order_is_two() {
    let m = rr_arm(0.7, 6, true);
    let exact = run(&m, &torques(), reference(), 1.0, 10);
    let tip_ref = exact.rows.last().unwrap();
    let err = |k: usize| {
        let o = run(&m, &torques(), ga(0.8), 1.0, k);
        let r = o.rows.last().unwrap();
        (r.tip[0] - tip_ref.tip[0]).hypot(r.tip[1] - tip_ref.tip[1])
    };
    let e: Vec<f64> = [100, 200, 400, 800].iter().map(|&k| err(k)).collect();
    for w in e.windows(2) {
        let p = (w[0] / w[1]).log2();
        assert!((1.8..2.3).contains(&p), "observed order {p}: {e:?}");
    }
}

/// Joints locked (prescribed constant motion), undamped, started in the first clamped mode:
/// the tip oscillates at the first frequency `modes` gives (zero crossings over 20 periods).
#[test]
fn free_vibration_at_the_modes_frequency() {
    for config in [Configuration::RR, Configuration::RP] {
        let g = Geometry {
            configuration: config,
            l1: 0.3,
            l2: 0.8,
            alpha0: 0.0,
            beta0: 0.2,
        };
        let m = Model::new(g, 8, 0.2, 0.1, 2.0, Some(0.02), None, None);
        let (q1, q2) = (0.4, 0.6);
        let w = natural_frequencies(&m, q1, q2).unwrap();
        // First mode shape, solved here independently: K φ = ω² M φ on the active block.
        let n = m.dofs();
        let mut q = vec![0.0; n];
        q[0] = q1;
        q[1] = q2;
        let act: Vec<usize> = m
            .active(q2)
            .unwrap()
            .into_iter()
            .filter(|&i| i >= 2)
            .collect();
        let mm = m.mass_matrix(&q);
        let pick =
            |a: &DMatrix<f64>| DMatrix::from_fn(act.len(), act.len(), |r, c| a[(act[r], act[c])]);
        let (mu, ku) = (pick(&mm), pick(&m.stiffness));
        let minv = mu.clone().try_inverse().unwrap();
        let e = (&minv * &ku).clone().eigen_approx();
        let shape = e.1;
        let w1_check = e.0.sqrt();
        assert!(
            (w1_check - w[0]).abs() < 1e-8 * w[0],
            "{w1_check} vs {}",
            w[0]
        );
        let mut s = State {
            t: 0.0,
            q: q.clone(),
            v: vec![0.0; n],
            acc: vec![0.0; n],
            a: vec![0.0; n],
        };
        let tipi = act.iter().position(|&i| i == 2 * m.elements + 2).unwrap();
        for (r, &i) in act.iter().enumerate() {
            s.q[i] = 0.01 * shape[r] / shape[tipi];
        }
        let drive = JointDrive::Motion([ex(&q1.to_string()), ex(&q2.to_string())]);
        let period = std::f64::consts::TAU / w[0];
        let steps = 4000;
        let grid = Grid {
            duration: 20.0 * period,
            steps,
            substeps: 1,
            control: None,
            before: 0,
            after: 0,
        };
        let mut st = ga(1.0).stepper();
        let o = Simulation::new(&m, &drive).run_from(st.as_mut(), grid, s, &mut |_| {});
        assert!(o.failure.is_none());
        let crossings: Vec<f64> = o
            .rows
            .windows(2)
            .filter(|p| p[0].w_tip > 0.0 && p[1].w_tip <= 0.0)
            .map(|p| p[0].t + (p[1].t - p[0].t) * p[0].w_tip / (p[0].w_tip - p[1].w_tip))
            .collect();
        let measured = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
        // Trapezoidal (ρ∞ = 1) period error ≈ (ωh)²/12 ≈ 2e-4 at 200 steps a period.
        let rel = (measured - period).abs() / period;
        assert!(
            rel < 5e-4,
            "{config:?}: period {measured} vs {period} (rel {rel})"
        );
    }
}

trait EigenApprox {
    fn eigen_approx(self) -> (f64, Vec<f64>);
}
impl EigenApprox for DMatrix<f64> {
    /// Smallest eigenvalue and its vector of a matrix similar to a symmetric one, by inverse
    /// iteration.
    fn eigen_approx(self) -> (f64, Vec<f64>) {
        let n = self.nrows();
        let lu = self.clone().lu();
        let mut x = nalgebra::DVector::from_element(n, 1.0);
        let mut lambda = 0.0;
        for _ in 0..200 {
            let y = lu.solve(&x).unwrap();
            let norm = y.norm();
            lambda = x.dot(&y) / x.dot(&x);
            x = y / norm;
        }
        (1.0 / lambda, x.iter().copied().collect())
    }
}

/// Implicit and explicit agree on a non-stiff case; the implicit method at the scene's step is
/// within 1 % of the peak elastic tip deflection and converges to the reference as the step
/// is refined.
#[test]
fn implicit_agrees_with_explicit_reference() {
    let m = rr_arm(0.7, 6, true);
    let exact = run(&m, &torques(), reference(), 2.0, 200);
    let peak = exact.rows.iter().fold(0.0f64, |a, r| a.max(r.w_tip.abs()));
    assert!(peak > 1e-3, "the case must deflect: {peak}");
    // 1 ms (the arm's scene step) within 1 % of the peak deflection, and 1/16 of it within
    // 2e-5, at least 20 times closer than at 1 ms. Measured: 4.2e-6 m at 1 ms, 1.25e-6 at
    // 1/4 ms, 8.2e-8 and 9.4e-8 at 1/16 ms with two evaluation orders of the residual that
    // agree to rounding (Newton's tolerance summed over 32 000 steps moves it by ~1e-8, so
    // the bound leaves room for that), a factor of 45–51 from 1 ms; not yet the asymptotic
    // 256 of h² (the damped high modes of ρ∞ = 0.9 are still pre-asymptotic at 1/4 ms).
    let mut first = None;
    for (steps, tol) in [(2000, 1e-2), (32000, 2e-5)] {
        let o = run(&m, &torques(), ga(0.9), 2.0, steps);
        let every = steps / 200;
        eprintln!(
            "m = {steps}: max tip error {} (peak deflection {peak})",
            exact
                .rows
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let s = &o.rows[i * every];
                    (s.tip[0] - r.tip[0]).hypot(s.tip[1] - r.tip[1])
                })
                .fold(0.0, f64::max)
        );
        let worst = exact
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let s = &o.rows[i * every];
                (s.tip[0] - r.tip[0]).hypot(s.tip[1] - r.tip[1])
            })
            .fold(0.0, f64::max);
        assert!(
            worst < tol * peak,
            "m = {steps}: tip error {worst} vs peak deflection {peak}"
        );
        if let Some(coarse) = first {
            assert!(
                worst * 20.0 < coarse,
                "m = {steps}: tip error {worst}, not 20 times below the 1 ms step's {coarse}"
            );
        }
        first.get_or_insert(worst);
    }
}

/// Stiff: E × 10⁴ and n = 40 (highest mode 3.4e7 rad/s). Generalized-α takes the 1 ms grid
/// step without blow-up over 0.2 s; the explicit method is bounded by the highest mode
/// (h ≲ 3.3/ω_max ≈ 1e-7 s) and needs thousands of steps for each 1 ms one. Compared over
/// the first 5 ms, where the explicit run is affordable. Long (the explicit run takes over a
/// minute in release): stage 2 of tools/test.sh.
#[test]
#[ignore = "long check (explicit reference at tiny steps): tools/test.sh stage 2"]
fn stiff_beam_implicit_at_grid_step_explicit_needs_tiny_steps() {
    let m = rr_arm(0.7e4, 40, false);
    let o = run(&m, &torques(), ga(0.8), 0.2, 200);
    assert!(
        o.rows
            .iter()
            .all(|r| r.w_tip.is_finite() && r.w_tip.abs() < 1e-3)
    );
    let short = run(&m, &torques(), ga(0.8), 0.005, 5);
    let e = run(
        &m,
        &torques(),
        Method::Explicit {
            pair: Pair::Dopri5,
            rtol: 1e-6,
            atol: 1e-9,
        },
        0.005,
        5,
    );
    let (ni, nx) = (short.counters.steps, e.counters.steps);
    assert!(nx > 1000 * ni, "explicit steps {nx} vs implicit {ni}");
    let (a, b) = (short.rows.last().unwrap(), e.rows.last().unwrap());
    let rigid_motion = (a.tip[0] - 1.1).hypot(a.tip[1]);
    let d = (a.tip[0] - b.tip[0]).hypot(a.tip[1] - b.tip[1]);
    // Five 1 ms steps through the start-up transient: O(h²) error of a few per cent.
    assert!(
        d < 5e-2 * rigid_motion,
        "implicit vs explicit tip {d} (motion {rigid_motion})"
    );
    eprintln!("stiff case, 5 ms: implicit {ni} steps, explicit {nx} steps; tip difference {d:e} m");
}

/// RP with prescribed motion: d2 sweeps nodes out of and into the hub. Each event sits at its
/// crossing time (d2 = L2 − k·le to 1e-12), both directions occur, captured coordinates are
/// zero after capture, and the energy balance (with hub work) converges.
#[test]
fn hub_events_located_in_both_directions() {
    let g = Geometry {
        configuration: Configuration::RP,
        l1: 0.2,
        l2: 0.8,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let d = Some(Rayleigh {
        alpha: 0.005,
        beta: 0.007,
        joints: true,
    });
    let m = Model::new(g, 5, 0.226, 0.0785, 0.004, Some(0.02), d, None);
    let q2 = ex("0.4 + 0.35*sin(2*t)");
    let drive = JointDrive::Motion([ex("0.5*sin(t)"), q2.clone()]);
    let mut errs = vec![];
    for steps in [400, 800, 1600] {
        let o = run(&m, &drive, ga(0.9), 4.0, steps);
        let captures = o.events.iter().filter(|e| e.capture).count();
        let releases = o.events.len() - captures;
        assert!(captures >= 4 && releases >= 4, "{:?}", o.events);
        for e in &o.events {
            let threshold = 0.8 - e.node as f64 * 0.16;
            let d2 = q2.eval_f64(e.t);
            let margin = if e.capture { 0.0 } else { 1e-10 * 0.8 };
            assert!((d2 - threshold - margin).abs() < 1e-11, "{e:?}: d2 {d2}");
        }
        errs.push(balance_error(&o).abs());
    }
    assert!(errs[2] < errs[0] / 8.0, "balance errors {errs:?}");
}

/// The spin-up of a 10 m beam (Simo & Vu-Quoc 1986; golden/scenes/forward/spinup.toml, ωs = 4
/// rad/s) with geometric stiffening matches the nonlinear (ANCF) reference's minimum tip
/// deflection −0.400 m within 1 % of it at the scene's own step; at ωs = 6 and 10 the
/// references −0.574 m and −0.858 m. Without stiffening the linear beam diverges (first clamped
/// frequency 3.80 rad/s < ωs) and the run says so in a warning.
#[test]
fn spin_up_with_geometric_stiffening() {
    use flexlink::scene::Scene;
    use flexlink::trajectory::Drive;
    let path = golden("forward/spinup.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    for (ws, reference, stiff) in [
        (4.0, -0.400, true),
        (6.0, -0.574, true),
        (10.0, -0.858, true),
        (4.0, -0.400, false),
    ] {
        let t = text
            .replace("q2 = \"4/15", &format!("q2 = \"{ws}/15"))
            .replace("+ 4*max", &format!("+ {ws}*max"))
            .replace(
                "geometric_stiffening = true",
                &format!("geometric_stiffening = {stiff}"),
            );
        let scene = Scene::from_str(&t, "spinup.toml").unwrap();
        let model = Model::from_robot(&scene.robot).unwrap();
        let Some(Drive::Motion { q1, q2 }) = &scene.drive else {
            panic!("motion drive")
        };
        let drive = JointDrive::Motion([q1.clone(), q2.clone()]);
        let s = scene.solver.as_ref().unwrap();
        let mut st = Method::from_settings(&s.integration).stepper();
        let grid = Grid {
            duration: s.duration,
            steps: s.steps,
            substeps: 1,
            control: None,
            before: 0,
            after: 0,
        };
        let o =
            Simulation::new(&model, &drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {});
        let min = o.rows.iter().map(|r| r.w_tip).fold(f64::INFINITY, f64::min);
        eprintln!(
            "spin-up ωs = {ws}, stiffening {stiff}: min tip deflection {min} m (reference {reference})"
        );
        if stiff {
            assert!(o.failure.is_none());
            assert!(
                (min - reference).abs() < 0.01 * reference.abs(),
                "ωs = {ws}: {min} vs {reference}"
            );
        } else {
            assert!(min < 10.0 * reference, "the linear beam diverges: {min}");
            assert!(
                o.warnings
                    .iter()
                    .any(|w| w.contains("first clamped frequency")),
                "{:?}",
                o.warnings
            );
        }
    }
}

/// A completed run whose energy balance is off by more than 1 % of its energy scale is
/// reported (the step does not resolve the motion), and a resolved one is not: the heavy-payload
/// extreme scene under its open-loop rigid forces at 1 substep (final energy ≈ 800 J where the
/// converged value is 0.725 J) and at 512 substeps (balance within 1 %, final energy within
/// 0.1 % of 1024 substeps'). (At 256 substeps the final energy is within 0.5 %: its violent
/// first step converges at 39 µs or is halved, depending on the Newton path.)
#[test]
fn unresolved_runs_are_reported_by_their_energy_balance() {
    use flexlink::run;
    use flexlink::simulate::energy_balance_warning;
    let path = golden("extreme/heavy_payload.toml");
    let scene = flexlink::scene::Scene::from_file(&path).unwrap();
    let model = Model::from_robot(&scene.robot).unwrap();
    let drive = run::forward_drive(&scene, &model).unwrap();
    let sv = scene.solver.as_ref().unwrap();
    let method = Method::from_settings(&sv.integration);
    let (coarse, _) = run::forward(&scene, &model, &drive, method, sv.steps, 1).unwrap();
    let w = energy_balance_warning(&coarse).expect("1 substep does not resolve it");
    assert!(w.contains("at t = 0.05 s"), "{w}");
    assert!(
        coarse.warnings.iter().any(|x| x == &w),
        "the run carries it"
    );
    let (fine, _) = run::forward(&scene, &model, &drive, method, sv.steps, 512).unwrap();
    assert!(
        energy_balance_warning(&fine).is_none(),
        "512 substeps resolve it"
    );
    let (finer, _) = run::forward(&scene, &model, &drive, method, sv.steps, 1024).unwrap();
    let (e1, e512, e1024) = (
        coarse.rows.last().unwrap().energy,
        fine.rows.last().unwrap().energy,
        finer.rows.last().unwrap().energy,
    );
    assert!((e512 - e1024).abs() < 1e-3 * e1024, "{e512} vs {e1024}");
    assert!(
        e1 > 100.0 * e1024,
        "the unresolved run is far off: {e1} vs {e1024}"
    );
}
