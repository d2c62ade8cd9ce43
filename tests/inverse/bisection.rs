//! The paper's inverse algorithm (SPEC §2): δ of eq. 21, the step bookkeeping, divergence
//! reported on one line with the rows written, and replay of the written forces through
//! `flexlink simulate` (the same integrator) reproducing the tip path.

use crate::common::{
    assert_force_maxima, bin, golden, read_csv, summary_figure, summary_json, temp_file,
};
use flexlink::inverse::bisection::delta;

/// δ is the distance from χ^C to the tangent line of the path at χ(t_i) (eq. 21): the normal
/// component of Δχ; |Δχ| where the path stands still.
#[test]
fn delta_is_normal_distance() {
    assert!((delta([0.3, 0.4], [2.0, 0.0]) - 0.4).abs() < 1e-15);
    assert!((delta([0.3, 0.4], [0.0, -5.0]) - 0.3).abs() < 1e-15);
    assert!((delta([1.0, 1.0], [1.0, 1.0])).abs() < 1e-15);
    assert!((delta([0.3, 0.4], [0.0, 0.0]) - 0.5).abs() < 1e-15);
}

const HEADER: &str = "t,q1,q2,q1_rigid,q2_rigid,f1,f2,f1_rigid,f2_rigid,tip_x,tip_y,w_tip,slope_tip,delta,tip_error,iterations";

/// On the paper's C_PR scene the algorithm diverges (as exact causal tip tracking of a
/// non-minimum-phase system does): one line naming the time and the cause, exit non-zero,
/// the rows reached written, each step's δ either below ε or the step at the cap; and the
/// written forces, replayed through `simulate`, reproduce the tip path that was reported.
#[test]
fn cpr_diverges_honestly_and_replays() {
    let out = temp_file("cpr_inv.csv");
    let o = bin()
        .args(["inverse", "--solver", "bisection", "--json"])
        .arg(golden("cpr.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8(o.stderr).unwrap();
    // one error line (beside it, warnings: the self-check's, on the diverging rows)
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| !l.starts_with("flexlink: warning:"))
        .collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    let err = errors[0];
    assert!(
        err.contains("diverged at t = ") || err.contains("did not converge at t = "),
        "{err}"
    );
    let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
    let stopped = summary["stopped"].as_str().unwrap_or_default();
    assert!(err.contains(stopped) && !stopped.is_empty(), "{summary}");
    let (header, rows) = read_csv(&out);
    assert_eq!(header.join(","), HEADER);
    assert!(rows.len() >= 2);
    assert_eq!(summary["steps_written"], rows.len() - 1);
    assert_eq!(summary["solver"], "bisection");
    assert_force_maxima(&summary, &header, &rows);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    for r in &rows[1..] {
        let (delta, iterations) = (r[13], r[15]);
        assert!(
            delta < 1e-6 || iterations == 60.0,
            "t = {}: δ {delta} after {iterations}",
            r[0]
        );
    }
    // Replay: the same integrator under the written forces, over the rows the run reached.
    let k = rows.len() - 1;
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("duration = 4.0", &format!("duration = {}", rows[k][0]))
        .replace("steps = 400", &format!("steps = {k}"));
    let short = temp_file("cpr_short.toml");
    std::fs::write(&short, text).unwrap();
    let replay = temp_file("cpr_replay.csv");
    let _ = bin()
        .arg("simulate")
        .arg(&short)
        .arg("--forces")
        .arg(&out)
        .arg("-o")
        .arg(&replay)
        .output()
        .unwrap();
    let (_, sim) = read_csv(&replay);
    // The replay re-runs exactly the integrations the run accepted (same stepper history,
    // same substep times, same held forces): its tip is the run's tip to the last bits, and so
    // within the run's own reported tip error of the path (the criterion, 1e-3 of the
    // path's size, holds with room to spare).
    let scale = 0.3; // the path's radius [m]
    assert_eq!(sim.len(), rows.len());
    for (a, b) in rows.iter().zip(&sim) {
        assert!((a[0] - b[0]).abs() < 1e-12);
        let t = a[0];
        let d = (a[9] - b[7]).hypot(a[10] - b[8]);
        assert!(d <= 1e-12, "t = {t}: replayed tip {d} m from the run's");
        let chi = [0.5 + 0.3 * t.cos(), 0.3 * t.sin()];
        let off = (b[7] - chi[0]).hypot(b[8] - chi[1]);
        assert!(
            off <= a[14] + 1e-3 * scale,
            "t = {t}: replayed tip {off} m off the path, reported {}",
            a[14]
        );
    }
}

/// The rigid robot (n = 0) with ε above the hold's one-step error, over the first 0.5 s: the
/// rigid forces are accepted at every step (no bisection) and the replay through `simulate` is
/// exact to Newton's tolerance. The tip does not stay exactly on the path: F^r(t_i) held over
/// (t_{i−1}, t_i] is the rigid force at the step's end, an O(Δt) bias in the velocity, so the
/// tip drifts — and halving Δt halves the drift (the independent check: a first-order
/// convergence study; the integration itself is second order and 1e3× finer).
#[test]
fn rigid_robot_accepts_its_rigid_forces() {
    let mut drift = vec![];
    for steps in [50, 100] {
        let text = std::fs::read_to_string(golden("rr.toml"))
            .unwrap()
            .replace("elements = 5", "elements = 0")
            .replace("epsilon = 1e-6", "epsilon = 1e-4")
            .replace("duration = 4.0", "duration = 0.5")
            .replace("steps = 400", &format!("steps = {steps}"));
        let scene = temp_file(&format!("rr_rigid_{steps}.toml"));
        std::fs::write(&scene, text).unwrap();
        let out = temp_file(&format!("rr_rigid_inv_{steps}.csv"));
        let o = bin()
            .args(["inverse", "--solver", "bisection", "--json"])
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (header, rows) = read_csv(&out);
        assert!(rows.iter().all(|r| r[15] == 0.0), "rigid forces accepted");
        // Accepting F^r at every step, the flexible-minus-rigid force is zero on every row,
        // and the summary says so.
        let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
        assert_force_maxima(&summary, &header, &rows);
        for k in 0..2 {
            let d = summary_figure(&summary, &format!("/max_force_difference/{k}"));
            assert_eq!(d, 0.0, "joint {k}: {summary}");
            assert!(summary_figure(&summary, &format!("/max_force/{k}")) > 0.0);
        }
        drift.push(rows.last().unwrap()[14]);
        let replay = temp_file(&format!("rr_rigid_replay_{steps}.csv"));
        let o = bin()
            .arg("simulate")
            .arg(&scene)
            .arg("--forces")
            .arg(&out)
            .arg("-o")
            .arg(&replay)
            .output()
            .unwrap();
        assert!(o.status.success());
        let (_, sim) = read_csv(&replay);
        for (a, b) in rows.iter().zip(&sim) {
            let d = (a[9] - b[7]).hypot(a[10] - b[8]);
            assert!(d < 1e-9, "t = {}: {d}", a[0]);
        }
    }
    let ratio = drift[0] / drift[1];
    assert!(drift[0] < 1e-3, "drift {drift:?}");
    assert!(
        (1.8..2.2).contains(&ratio),
        "drift {drift:?}: ratio {ratio}"
    );
}

/// The paper's step-5 loop compares each midpoint's δ with the previous one's, not with the
/// bracket's ends, so it can discard the side that holds the answer. A one-dimensional
/// stand-in for δ(F) = |F − 1| on \[F^r, F^U\] = \[0, 4\]: the first midpoint 2 ties with
/// F^r (δ = 1 both), the loop sets F^r := 2 and never returns below 2.
#[test]
fn the_papers_loop_can_lose_the_root() {
    let d = |f: f64| (f - 1.0).abs();
    let (mut fr, mut fu) = (0.0f64, 4.0f64);
    let mut prev = d(fr);
    let mut fm = fr;
    for _ in 0..60 {
        fm = 0.5 * (fr + fu);
        let df = prev;
        prev = d(fm);
        if df < prev { fu = fm } else { fr = fm }
    }
    assert!(fm >= 2.0 && d(fm) >= 1.0, "ended at {fm}");
}

/// The self-check (`inverse::replay`): the refined replay's difference from the run estimates
/// the run's integration error, so for the second-order method it falls about fourfold when
/// the run's substeps double from 2 to 4 (a convergence study on the rigid robot of
/// `rigid_robot_accepts_its_rigid_forces`, which the paper's algorithm tracks for 0.5 s; from
/// 1 to 2 the ratio is 5.5, not yet asymptotic).
#[test]
fn self_check_falls_with_the_square_of_the_step() {
    use flexlink::integrate::Method;
    use flexlink::inverse::{bisection, replay};
    let text = std::fs::read_to_string(golden("rr.toml"))
        .unwrap()
        .replace("elements = 5", "elements = 0")
        .replace("epsilon = 1e-6", "epsilon = 1e-4")
        .replace("duration = 4.0", "duration = 0.5")
        .replace("steps = 400", "steps = 50");
    let scene = flexlink::scene::Scene::from_str(&text, "rr_rigid").unwrap();
    let model = flexlink::model::Model::from_robot(&scene.robot).unwrap();
    let traj = scene.trajectory.as_ref().unwrap();
    let sv = scene.solver.as_ref().unwrap();
    let method = Method::from_settings(&sv.integration);
    let mut d = vec![];
    for k in [2, 4] {
        let mut settings =
            flexlink::run::bisection_settings(&scene, &model, sv.steps, sv.bisection.epsilon)
                .unwrap();
        // (a study of fixed steps: the default chooses them by accuracy instead)
        settings.substeps = k;
        settings.control = None;
        let o = bisection::solve(&model, traj, settings, method, &mut |_| {});
        assert!(o.failure.is_none(), "{:?}", o.failure);
        d.push(
            replay::refined_difference(&model, &o, traj, &settings, method)
                .unwrap()
                .difference,
        );
    }
    let ratio = d[0] / d[1];
    assert!(
        d[0] < 1e-4 && (3.0..5.5).contains(&ratio),
        "differences {d:?}, ratio {ratio}"
    );
}

/// `inverse` gives the model-validity warning of `simulate` (link 2 turning faster than its
/// first clamped frequency, where the linear beam without geometric stiffening softens and is
/// not valid), for both solvers: the paper's algorithm on the RR scene whips link 2 past
/// ω₁ ≈ 10.2 rad/s as it diverges, the whole-horizon solver's rates on the same scene stay
/// near the path's (about 1.6 rad/s) and do not warn.
#[test]
fn inverse_warns_where_the_linear_beam_is_not_valid() {
    let run = |solver: &str| {
        let o = bin()
            .args(["inverse", "--solver", solver, "-o"])
            .arg(temp_file(&format!("rr_{solver}.csv")))
            .arg(golden("rr.toml"))
            .output()
            .unwrap();
        String::from_utf8(o.stderr).unwrap()
    };
    let paper = run("bisection");
    assert!(
        paper
            .lines()
            .any(|l| l.starts_with("flexlink: warning:") && l.contains("first clamped frequency")),
        "{paper}"
    );
    let horizon = run("horizon");
    assert!(!horizon.contains("first clamped frequency"), "{horizon}");
}

/// Link 2's angle is φ = q1 (R joint 1) + q2 (R joint 2): its rate sums the revolute joints'.
#[test]
fn link2_rate_sums_the_revolute_joints() {
    use flexlink::model::Model;
    use flexlink::scene::Scene;
    let rate = |name: &str| {
        let m = Model::from_robot(&Scene::from_file(&golden(name)).unwrap().robot).unwrap();
        flexlink::simulate::link2_rate(&m, [2.0, 3.0])
    };
    assert_eq!(rate("rr.toml"), 5.0);
    assert_eq!(rate("crp.toml"), 2.0);
    assert_eq!(rate("cpr.toml"), 3.0);
    assert_eq!(rate("pp.toml"), 0.0);
}

/// The paper's algorithm's rows are what its forces do: its forces, held over each grid step,
/// replayed by the explicit Dormand–Prince 5(4) at rtol 1e-10 (an integrator independent of
/// the generalized-α steps the run took, one call per grid step with its own control),
/// reproduce every written tip row up to where the run stops, to 1 % of the rows' peak tip
/// deflection (the accuracy `solver.rtol`'s default promises a forward run). On the four
/// top-level golden scenes (the paper's algorithm diverges on each, as in the paper; measured
/// worst: C_RP 0.73 %, in its last row before the stop, the others below 0.02 %). C_RP with the
/// aligned hub is left out: its free part starts short, and the explicit reference crawls at
/// the steps its top modes need (tests/hub/main.rs runs the algorithm on it).
#[test]
fn rows_replay_true_through_an_independent_integrator() {
    use flexlink::integrate::Method;
    use flexlink::integrate::explicit::Pair;
    use flexlink::model::Model;
    use flexlink::run::{InverseSolver, command};
    use flexlink::scene::Scene;
    use flexlink::simulate::forces::ForceInput;
    use flexlink::simulate::{Grid, JointDrive, Simulation};
    for name in ["cpr.toml", "crp.toml", "pp.toml", "rr.toml"] {
        let s = Scene::from_file(&golden(name)).unwrap();
        let m = Model::from_robot(&s.robot).unwrap();
        let run = command::inverse(&s, &m, InverseSolver::Bisection, &mut |_| {}).unwrap();
        // up to where it stops: without the row at which a diverging run stops (thrown off
        // the path or the link, its violent motion is the stop test's evidence, not a result)
        let all = &run.outcome.rows;
        let rows = &all[..all.len() - usize::from(run.outcome.failure.is_some())];
        assert!(rows.len() >= 3, "{name}: {} rows", rows.len());
        let sv = s.solver.as_ref().unwrap();
        let dt = sv.duration / sv.steps as f64;
        let drive = JointDrive::Forces(ForceInput::Table {
            t: rows.iter().map(|r| r.t).collect(),
            f: rows.iter().map(|r| r.f).collect(),
            linear: false,
        });
        let (q0, qd0) = flexlink::run::setup::forward_start(&s, &m).unwrap();
        let last = rows.last().unwrap().t;
        let grid = Grid {
            duration: last,
            steps: (last / dt).round() as usize,
            substeps: 1,
            control: None,
            before: 0,
            after: 0,
        };
        let mut stepper = Method::Explicit {
            pair: Pair::Dopri5,
            rtol: 1e-10,
            atol: 1e-12,
        }
        .stepper();
        let r = Simulation::new(&m, &drive).run(stepper.as_mut(), grid, q0, qd0, &mut |_| {});
        assert!(r.failure.is_none(), "{name}: reference {:?}", r.failure);
        assert_eq!(r.rows.len(), rows.len(), "{name}: the same grid");
        let peak = rows.iter().map(|x| x.w_tip.abs()).fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for (a, b) in rows.iter().zip(&r.rows) {
            assert!((a.t - b.t).abs() < 1e-9, "{name}: t {} vs {}", a.t, b.t);
            let d = (a.tip[0] - b.tip[0]).hypot(a.tip[1] - b.tip[1]);
            assert!(
                d <= 0.01 * peak,
                "{name}: the row at t = {} s is {d} m off the independent replay (peak deflection {peak} m; {:?})",
                a.t,
                run.outcome.failure.as_ref().map(|e| e.to_string())
            );
            worst = worst.max(d / peak);
        }
        eprintln!(
            "{name}: {} rows, worst {:.3} % of the peak",
            rows.len(),
            100.0 * worst
        );
    }
}
