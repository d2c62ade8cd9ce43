//! Steps chosen by accuracy (`integrate::control`, `solver.rtol`): each scene's default forward
//! run (`flexlink simulate` without `--substeps`) against an independent truth, the explicit
//! Dormand–Prince 5(4) at rtol 1e-10 through the same driver (hub events, prescribed motion);
//! the error's fall with rtol; fixed substeps still fixed; the controller's limits reported.

use super::common::golden;
use flexlink::integrate::control::{Control, Controller};
use flexlink::integrate::explicit::Pair;
use flexlink::integrate::{Method, State};
use flexlink::model::Model;
use flexlink::run::{self, command};
use flexlink::scene::Scene;
use flexlink::simulate::{JointDrive, Outcome};

/// The accuracy the default `solver.rtol` promises (docs/decisions.md): 1 % of the peak tip
/// deflection, and of each prescribed-motion joint force's peak.
const PROMISE: f64 = 0.01;

fn scene(path: &std::path::Path) -> (Scene, Model) {
    let s = Scene::from_file(path).unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    (s, m)
}

fn held_out(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/simulate/scenes")
        .join(name)
}

/// The reference: the scene's default drive integrated by Dormand–Prince 5(4) at rtol 1e-10
/// (atol 1e-12 m or rad), one call per grid step (its own control inside).
fn reference(s: &Scene, m: &Model) -> Outcome {
    let sv = s.solver.as_ref().unwrap();
    let drive = run::forward_drive(s, m).unwrap();
    let method = Method::Explicit {
        pair: Pair::Dopri5,
        rtol: 1e-10,
        atol: 1e-12,
    };
    let (o, _) = run::forward(s, m, &drive, method, sv.steps, 1).unwrap();
    assert!(o.failure.is_none(), "{}: {:?}", s.source, o.failure);
    o
}

/// max_i |x_i − x_ref,i| / max_i |x_ref,i| of one column.
fn relative(o: &Outcome, r: &Outcome, col: &dyn Fn(&flexlink::simulate::Row) -> f64) -> f64 {
    assert_eq!(o.rows.len(), r.rows.len());
    let peak = r.rows.iter().map(|x| col(x).abs()).fold(0.0, f64::max);
    let d = o
        .rows
        .iter()
        .zip(&r.rows)
        .map(|(a, b)| (col(a) - col(b)).abs())
        .fold(0.0, f64::max);
    d / peak
}

/// The scene's default run as `flexlink simulate` makes it.
fn default_run(s: &Scene, m: &Model) -> command::SimulateRun {
    let r = command::simulate(s, m, None, None, &mut |_| {}).unwrap();
    assert!(
        r.outcome.failure.is_none(),
        "{}: {:?}",
        s.source,
        r.outcome.failure
    );
    r
}

/// At each scene's default settings the tip deflection is within 1 % of the reference's peak
/// deflection, and a prescribed motion's joint forces within 1 % of their peaks — on the four
/// top-level golden scenes (open-loop rigid forces along their paths) and on held-out scenes:
/// an undamped RR arm under smooth torques, prescribed motions of PR, of RP and of PP with the
/// hub crossing nodes (captures and releases in the run).
#[test]
fn default_runs_are_within_one_percent_of_the_reference() {
    let mut scenes: Vec<_> = ["cpr.toml", "crp.toml", "pp.toml", "rr.toml"]
        .iter()
        .map(|n| golden(n))
        .collect();
    for n in [
        "rr_undamped.toml",
        "pr_motion.toml",
        "rp_motion.toml",
        "pp_motion.toml",
    ] {
        scenes.push(held_out(n));
    }
    for p in scenes {
        let (s, m) = scene(&p);
        let r = reference(&s, &m);
        let run = default_run(&s, &m);
        let o = &run.outcome;
        assert_eq!(run.substeps, 0, "{}: steps chosen by accuracy", s.source);
        // within the promise, a warning that the floor left the motion unresolved is a false alarm
        assert!(
            !o.warnings.iter().any(|w| w.contains("floor step")),
            "{}: {:?}",
            s.source,
            o.warnings
        );
        let tip = relative(o, &r, &|x| x.w_tip);
        assert!(
            tip < PROMISE,
            "{}: tip {:.3} % of its peak",
            s.source,
            100.0 * tip
        );
        if let JointDrive::Motion(_) = run::forward_drive(&s, &m).unwrap() {
            for k in 0..2 {
                let f = relative(o, &r, &|x| x.f[k]);
                assert!(f < PROMISE, "{}: f{} {:.3} %", s.source, k + 1, 100.0 * f);
            }
        }
        if p.ends_with("rp_motion.toml") || p.ends_with("pp_motion.toml") {
            assert!(
                o.events.iter().any(|e| e.capture) && o.events.iter().any(|e| !e.capture),
                "{}: the hub crosses nodes both ways",
                s.source
            );
        }
    }
}

/// The achieved error falls with rtol: the tolerance is per unit step, so for the second-order
/// method h² ∝ rtol and the error ∝ rtol. Each tenfold tightening must cut the tip error (and,
/// for the prescribed motion with hub crossings, the joint force f1's) at least threefold (the
/// measured factors are 6 to 9, docs/integration-step.md; 3 leaves room for the running scale,
/// which differs between runs) and never raise the joint rates' error (the Newton test on the
/// velocity keeps q̇ converging, issue: the review's refinement study).
#[test]
fn the_error_falls_in_proportion_to_rtol() {
    for name in ["rp_motion.toml", "rr_undamped.toml"] {
        let (s, m) = scene(&held_out(name));
        let sv = s.solver.as_ref().unwrap();
        let r = reference(&s, &m);
        let drive = run::forward_drive(&s, &m).unwrap();
        let ga = Method::GeneralizedAlpha {
            rho_inf: sv.integration.rho_inf,
        };
        let mut last: Option<[f64; 3]> = None;
        for rtol in [1e-2, 1e-3, 1e-4] {
            let (o, _) =
                run::forward_stepping(&s, &m, &drive, ga, sv.steps, 1, Some(Control { rtol }))
                    .unwrap();
            assert!(o.failure.is_none(), "{name} at {rtol}: {:?}", o.failure);
            let e = [
                relative(&o, &r, &|x| x.w_tip),
                relative(&o, &r, &|x| x.f[0]),
                relative(&o, &r, &|x| x.qd[1]),
            ];
            if let Some(p) = last {
                assert!(p[0] / e[0] >= 3.0, "{name}: tip {p:?} -> {e:?} at {rtol}");
                if name == "rp_motion.toml" {
                    assert!(p[1] / e[1] >= 3.0, "{name}: f1 {p:?} -> {e:?} at {rtol}");
                } else {
                    assert!(e[2] <= p[2], "{name}: q2 rate {p:?} -> {e:?} at {rtol}");
                }
            }
            last = Some(e);
        }
    }
}

/// `solver.substeps` (and `--substeps`) still force fixed steps: the same rows whether the
/// scene sets the key or the command line does, and `solver.rtol` has no effect on them.
#[test]
fn fixed_substeps_ignore_rtol() {
    let text = std::fs::read_to_string(golden("rr.toml")).unwrap();
    let fixed = text.replace("steps = 400", "steps = 400\nsubsteps = 3");
    let (a, m) = (
        Scene::from_str(&fixed, "fixed").unwrap(),
        Model::from_robot(&Scene::from_str(&fixed, "fixed").unwrap().robot).unwrap(),
    );
    let b = Scene::from_str(
        &fixed.replace("substeps = 3", "substeps = 3\nrtol = 1e-6"),
        "b",
    )
    .unwrap();
    let c = Scene::from_str(
        &text.replace("steps = 400", "steps = 400\nrtol = 1e-6"),
        "c",
    )
    .unwrap();
    let ra = command::simulate(&a, &m, None, None, &mut |_| {}).unwrap();
    let rb = command::simulate(&b, &m, None, None, &mut |_| {}).unwrap();
    let rc = command::simulate(&c, &m, None, Some(3), &mut |_| {}).unwrap();
    assert_eq!(ra.substeps, 3);
    assert!(ra.outcome.control.is_none() && rc.outcome.control.is_none());
    assert_eq!(ra.outcome.rows, rb.outcome.rows);
    assert_eq!(ra.outcome.rows, rc.outcome.rows);
}

/// `solver.rtol` outside (0, 1), or not a number, is a one-line error naming the key and the
/// file.
#[test]
fn bad_rtol_names_the_key_and_file() {
    let text = std::fs::read_to_string(golden("rr.toml")).unwrap();
    for bad in ["0", "-1e-3", "1", "2.5", "\"tight\"", "nan", "inf"] {
        let t = text.replace("steps = 400", &format!("steps = 400\nrtol = {bad}"));
        let e = Scene::from_str(&t, "bad.toml").unwrap_err().to_string();
        assert!(
            e.contains("solver.rtol") && e.contains("bad.toml") && !e.contains('\n'),
            "rtol = {bad}: {e}"
        );
    }
}

/// The controller's limits are reported, not hidden: a step at the minimum whose error is still
/// above the tolerance is accepted, counted with its time, and named by the run's warning.
#[test]
fn a_step_at_the_minimum_above_the_tolerance_is_reported() {
    let (_, m) = scene(&golden("rr.toml"));
    let dt = 0.01;
    let mut c = Controller::new(&m, Control { rtol: 1e-3 }, 0.1, dt);
    let a = State::zeros(m.dofs());
    let mut b = a.clone();
    let free: Vec<usize> = (0..m.dofs()).filter(|&i| i != 2 && i != 3).collect();
    // an acceleration jump of 1e9 m/s² on a tip coordinate: no step can meet the tolerance
    let tip = m.dofs() - 2;
    b.a[tip] = 1e9;
    b.q[tip] = 1.0;
    let mut h = c.next_step(dt);
    let mut rejected = 0;
    loop {
        b.t = h;
        let r = c.error(&a, &b, h, &free);
        if c.judge(h, r, &b) {
            break;
        }
        rejected += 1;
        h = c.next_step(dt);
        assert!(rejected < 100, "the controller reaches its minimum step");
    }
    let st = c.stats();
    assert!((h - dt * flexlink::integrate::control::MIN_STEP_FRACTION).abs() < 1e-9 * h);
    assert_eq!(st.below_tolerance.0, 1);
    assert_eq!(st.below_tolerance.1, h);
    let w = flexlink::simulate::control_warnings(&c);
    assert_eq!(w.len(), 1);
    assert!(
        w[0].contains("floor step") && w[0].contains("solver.rtol"),
        "{}",
        w[0]
    );
}

/// A torque step on an undamped arm at rest excites its highest modes: the controller either
/// resolves them (h_max·ω_max ≤ 2, no warning) or the run says plainly that it does not,
/// naming the jump's time. On the flexible arm the content is large and the steps resolve it;
/// the warning itself is checked on the same arm 10⁶ times stiffer with the statistics of a
/// run whose steps stayed at the grid step (a stiffer arm's run under the step is not
/// resolvable in the controller's step budget: it stops with the step-limit error naming the
/// time, docs/forward.md).
#[test]
fn unresolved_high_modes_after_a_force_step_are_said() {
    let text = std::fs::read_to_string(held_out("rr_undamped.toml"))
        .unwrap()
        .replace("f1 = \"0.2*sin(2*t)\"", "f1 = \"0\"")
        .replace("f2 = \"-0.05*sin(3*t)^2\"", "f2 = \"0.05\"")
        .replace("duration = 4.0", "duration = 0.5")
        .replace("steps = 400", "steps = 50");
    let s = Scene::from_str(&text, "step.toml").unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    let r = command::simulate(&s, &m, None, None, &mut |_| {}).unwrap();
    assert!(r.outcome.failure.is_none(), "{:?}", r.outcome.failure);
    let st = r.outcome.control.unwrap();
    let w_max = flexlink::integrate::highest_frequency(&m, [0.0, 0.0]);
    let said = |w: &[String]| {
        w.iter()
            .any(|w| w.contains("force jumps at t = 0 s") && w.contains("not resolved"))
    };
    assert!(
        st.h_max * w_max <= flexlink::integrate::MAX_H_OMEGA && !said(&r.outcome.warnings),
        "h_max {} s, ω_max {w_max} rad/s: {:?}",
        st.h_max,
        r.outcome.warnings
    );
    let stiff = Scene::from_str(
        &text.replace("youngs_modulus = 7e10", "youngs_modulus = 7e16"),
        "stiff.toml",
    )
    .unwrap();
    let ms = Model::from_robot(&stiff.robot).unwrap();
    let long = flexlink::integrate::control::ControlStats {
        accepted: 50,
        h_max: 0.01,
        h_min: 0.01,
        ..Default::default()
    };
    let w = flexlink::simulate::unresolved_modes_warning(&ms, &long, Some(0.0), [0.0, 0.0]);
    assert!(
        w.as_ref().is_some_and(|w| said(std::slice::from_ref(w))),
        "{w:?}"
    );
    // no jump, no warning; resolving steps, no warning
    assert!(flexlink::simulate::unresolved_modes_warning(&ms, &long, None, [0.0; 2]).is_none());
    let fine = flexlink::integrate::control::ControlStats {
        h_max: 1.0 / flexlink::integrate::highest_frequency(&ms, [0.0; 2]),
        ..long
    };
    assert!(
        flexlink::simulate::unresolved_modes_warning(&ms, &fine, Some(0.0), [0.0; 2]).is_none()
    );
}

/// The floor's warning is raised where the floor admits more error than the tolerance allows
/// over the run: the undamped golden RR arm that rings at its highest modes after every
/// held-force jump completes with it (docs/forward.md; its 19 % tip error against a 512-substep
/// run is measured there).
#[test]
fn a_run_ringing_at_the_floor_completes_with_the_warning() {
    let (s, m) = scene(&golden("pinocchio/rr_circle_plain.toml"));
    let r = default_run(&s, &m);
    let w: Vec<_> = r
        .outcome
        .warnings
        .iter()
        .filter(|w| w.contains("floor step"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.outcome.warnings);
    let st = r.outcome.control.unwrap();
    assert!(
        st.beyond_tolerance > 0.0 && st.below_tolerance.0 > 0,
        "{st:?}"
    );
}

/// A drive that throws the arm (f2 = exp(1000·t) N on C_PR) ends in bounded work: a failed
/// Newton iteration cuts the step below the floor at most MAX_BELOW_FLOOR times (found by the
/// hostile-input property test, where it crept on at nanosecond steps to the 10⁶-step limit).
#[test]
fn a_throwing_drive_does_not_creep_below_the_floor() {
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("duration = 4.0", "duration = 0.1")
        .replace("steps = 400", "steps = 10")
        + "\n[drive]\nf1 = \"t^2.5\"\nf2 = \"exp(1000*t)\"\n";
    let s = Scene::from_str(&text, "throw.toml").unwrap();
    let m = Model::from_robot(&s.robot).unwrap();
    match command::simulate(&s, &m, None, None, &mut |_| {}) {
        Ok(r) => {
            let st = r.outcome.control.unwrap();
            assert!(
                st.below_floor <= flexlink::integrate::control::MAX_BELOW_FLOOR
                    && st.accepted < 100_000,
                "{st:?}"
            );
        }
        Err(e) => assert!(e.to_string().contains("t ="), "{e}"),
    }
}
