//! Desired tip paths and drives (`src/trajectory.rs`): circle derivatives against the analytic
//! ones, the C_RP scene's circle against the paper's own formula for it, and drives.

use std::f64::consts::PI;
use std::path::PathBuf;

use flexlink::scene::Scene;
use flexlink::trajectory::{Drive, Trajectory};

/// AD against closed-form derivatives of sin/cos in f64: a few roundings each, 16·ε relative to
/// the size of the terms (r·ω² at most a few units here).
const TOL: f64 = 16.0 * f64::EPSILON;

fn close(a: [f64; 2], b: [f64; 2], scale: f64) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (x - y).abs() <= TOL * (1.0 + scale))
}

#[test]
fn circle_position_velocity_acceleration() {
    let (cx, cy, r, w, phi) = (0.5, -0.1, 0.3, -1.7, 0.4);
    let c = Trajectory::Circle {
        center: [cx, cy],
        radius: r,
        omega: w,
        phase: phi,
    };
    for t in [0.0, 0.3, 1.0, 3.9] {
        let a: f64 = w * t + phi;
        let (p, v, acc) = c.derivatives(t);
        assert!(
            close(p, [cx + r * a.cos(), cy + r * a.sin()], 1.0),
            "t = {t}: {p:?}"
        );
        assert!(
            close(v, [-r * w * a.sin(), r * w * a.cos()], r * w.abs()),
            "t = {t}: {v:?}"
        );
        let want = [-r * w * w * a.cos(), -r * w * w * a.sin()];
        assert!(close(acc, want, r * w * w), "t = {t}: {acc:?}");
        assert_eq!(c.position(t), p);
    }
}

#[test]
fn crp_circle_is_the_papers_path() {
    // scenes/crp.toml's comment, from the paper's Table 2:
    // chi = (0.4 + 0.2 sin(pi t/3 - pi/2), 0.2 sin(pi t/3)), clockwise from (0.2, 0)
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/scenes/crp.toml");
    let scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let Some(circle) = scene.trajectory else {
        panic!("crp.toml has a trajectory");
    };
    let paper = Trajectory::from_exprs("0.4 + 0.2*sin(pi*t/3 - pi/2)", "0.2*sin(pi*t/3)")
        .unwrap_or_else(|(i, e)| panic!("member {i}: {e}"));
    assert!(close(circle.position(0.0), [0.2, 0.0], 1.0));
    for i in 0..=60 {
        let t = f64::from(i) * 0.1;
        let (p, v, a) = circle.derivatives(t);
        let (q, u, b) = paper.derivatives(t);
        assert!(close(p, q, 1.0), "t = {t}: {p:?} vs {q:?}");
        assert!(close(v, u, 1.0), "t = {t}: {v:?} vs {u:?}");
        assert!(close(a, b, 1.0), "t = {t}: {a:?} vs {b:?}");
    }
    // clockwise about (0.4, 0) from its leftmost point (0.2, 0) is upwards, at r·|ω| = 0.2·π/3
    let (_, v0, _) = circle.derivatives(0.0);
    assert!(v0[1] > 0.0 && v0[0].abs() < 1e-15);
    assert!((v0[1] - 0.2 * PI / 3.0).abs() < TOL);
}

#[test]
fn expression_errors_say_which_member() {
    assert!(matches!(Trajectory::from_exprs("t", "t +"), Err((1, _))));
    assert!(matches!(Trajectory::from_exprs("(", "t"), Err((0, _))));
}

#[test]
fn drive_values_and_derivatives() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/scenes/cpr.toml"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let text = format!("{text}\n[drive]\nq1 = \"0.1*t^2\"\nq2 = \"sin(t)\"\n");
    let scene = Scene::from_str(&text, "cpr+drive").unwrap_or_else(|e| panic!("{e}"));
    let Some(drive) = scene.drive else {
        panic!("drive expected");
    };
    assert!(!drive.is_forces());
    let t = 0.8_f64;
    let (q, qd, qdd) = drive.derivatives(t);
    assert!(close(q, [0.1 * t * t, t.sin()], 1.0));
    assert!(close(qd, [0.2 * t, t.cos()], 1.0));
    assert!(close(qdd, [0.2, -t.sin()], 1.0));
    assert_eq!(drive.values(t), q);
    assert_eq!(drive.to_string(), "motion: q1(t) = 0.1*t^2, q2(t) = sin(t)");
    let [a, b] = drive.exprs();
    assert_eq!((a.source(), b.source()), ("0.1*t^2", "sin(t)"));
    assert!(matches!(drive, Drive::Motion { .. }));
}

#[test]
fn display() {
    let c = Trajectory::Circle {
        center: [0.5, 0.0],
        radius: 0.3,
        omega: 1.0,
        phase: 0.0,
    };
    assert_eq!(
        c.to_string(),
        "circle: center (0.5, 0) m, radius 0.3 m, omega 1 rad/s, phase 0 rad"
    );
    let e = Trajectory::from_exprs("t", "2*t").unwrap_or_else(|(_, e)| panic!("{e}"));
    assert_eq!(e.to_string(), "expr: x(t) = t m, y(t) = 2*t m");
}

/// A path expression that is not finite at a grid time is an error naming the key, the
/// expression and the time (here √t, whose rate 1/(2√t) is infinite at t = 0).
#[test]
fn a_path_with_an_infinite_rate_is_an_error_naming_key_and_time() {
    let path = Trajectory::from_exprs("0.5 + 0.1*sqrt(t)", "0.3").unwrap();
    let e = path.checked_derivatives(0.0).unwrap_err();
    assert_eq!(e.key, "trajectory.x");
    assert_eq!(e.t, 0.0);
    assert!(path.checked_derivatives(0.1).is_ok());
    let path = Trajectory::from_exprs("0.5", "ln(t - 1)").unwrap();
    let e = path.checked_derivatives(0.5).unwrap_err();
    assert_eq!(e.key, "trajectory.y");
    assert_eq!(
        e.to_string(),
        "trajectory.y = \"ln(t - 1)\" is not finite at t = 0.5 s: value NaN, first derivative \
         -2, second derivative -4"
    );
}

const POLE_SCENE: &str = "configuration = \"RR\"
[link1]
length = 0.5
mass = 0.5
[link2]
length = 0.5
mass_per_length = 0.3
youngs_modulus = 7e10
second_moment = 1e-11
elements = 2
[solver]
duration = 0.5
steps = 50
";

fn forward(drive: &str) -> flexlink::simulate::Outcome {
    use flexlink::simulate::{Grid, JointDrive, Simulation, forces::ForceInput};
    let scene = Scene::from_str(&format!("{POLE_SCENE}[drive]\n{drive}"), "pole.toml").unwrap();
    let model = flexlink::model::Model::from_robot(&scene.robot).unwrap();
    let drive = match scene.drive.as_ref().unwrap() {
        Drive::Forces { f1, f2 } => JointDrive::Forces(ForceInput::Expr([f1.clone(), f2.clone()])),
        Drive::Motion { q1, q2 } => JointDrive::Motion([q1.clone(), q2.clone()]),
    };
    let sv = scene.solver.as_ref().unwrap();
    let grid = Grid {
        duration: sv.duration,
        steps: sv.steps,
        substeps: 2,
        control: None,
        before: 0,
        after: 0,
    };
    let mut stepper = flexlink::integrate::Method::from_settings(&sv.integration).stepper();
    Simulation::new(&model, &drive).run(stepper.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {})
}

/// A pole of a drive at a grid time stops the run there with an error naming the key, the
/// expression and the time (t_10 = 0.5·10/50 = 0.1 exactly), never a hang; the rows before it
/// are finite.
#[test]
fn a_drive_pole_at_a_grid_time_stops_the_run() {
    use flexlink::simulate::SimError;
    let out = forward("f1 = \"1/(t-0.1)\"\nf2 = \"0\"\n");
    match &out.failure {
        Some(SimError::Drive(e)) => {
            assert_eq!((e.key, e.t), ("drive.f1", 0.1));
            assert_eq!(
                out.failure.as_ref().unwrap().to_string(),
                "drive.f1 = \"1/(t-0.1)\" is not finite at t = 0.1 s: value inf"
            );
        }
        other => panic!("expected a drive error, got {other:?}"),
    }
    assert_eq!(out.rows.len(), 10);
    assert!(
        out.rows
            .iter()
            .all(|r| r.q.iter().chain(&r.f).all(|x| x.is_finite()))
    );
    // a prescribed motion: ln(t) is −inf at the start
    let out = forward("q1 = \"ln(t)\"\nq2 = \"0.5\"\n");
    match &out.failure {
        Some(SimError::Drive(e)) => assert_eq!((e.key, e.t), ("drive.q1", 0.0)),
        other => panic!("expected a drive error, got {other:?}"),
    }
    // q2's rate is infinite at t = 0.2, a grid time
    let out = forward("q1 = \"0.1*t\"\nq2 = \"0.5 + sqrt(abs(t - 0.2))\"\n");
    match &out.failure {
        Some(SimError::Drive(e)) => assert_eq!(e.key, "drive.q2"),
        other => panic!("expected a drive error, got {other:?}"),
    }
}
