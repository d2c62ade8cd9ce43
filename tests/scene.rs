//! Scene files (SPEC §3, `src/scene/`): the shipped scenes parse to the paper's Table 2, every
//! rule refuses its bad scene with a one-line message that names the file and the key, and no
//! input makes the reader panic.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use flexlink::integrate::settings::Integrator;
use flexlink::inverse::bisection::Step4;
use flexlink::inverse::horizon;
use flexlink::robot::{Branch, Configuration, JointKind};
use flexlink::scene::{Scene, SceneError, Solver};
use flexlink::trajectory::{Drive, Trajectory};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const FILE: &str = "bad.toml";

/// A valid PR scene using every section (the paper's C_PR values).
const BASE: &str = r#"
configuration = "PR"
gravity = [0.0, -9.81]

[link1]
length = 0.2
mass = 0.157

[link2]
length = 0.8
mass_per_length = 0.0785
youngs_modulus = 2e10
second_moment = 2e-13
elements = 5
geometric_stiffening = false

[payload]
mass = 0.020

[joints]
alpha0 = 0.0
branch = "positive"

[damping]
alpha = 0.005
beta = 0.007
joints = true

[trajectory]
kind = "circle"
center = [0.5, 0.0]
radius = 0.3
omega = 1.0
phase = 0.0

[solver]
duration = 4.0
steps = 400
epsilon = 1e-6
kappa = 3
max_iterations = 60

[drive]
f1 = "0.1*sin(t)"
f2 = "0"

[initial]
q = [0.1, 0.2]
qd = [0.0, 0.5]
"#;

/// The smallest valid scene: only the required keys.
const MINIMAL: &str = r#"
configuration = "RR"
[link1]
length = 0.2
mass = 0.157
[link2]
length = 0.8
mass_per_length = 0.0785
youngs_modulus = 2e10
second_moment = 2e-13
elements = 0
"#;

fn ok(text: &str) -> Scene {
    match Scene::from_str(text, FILE) {
        Ok(s) => s,
        Err(e) => panic!("scene should parse: {e}"),
    }
}

fn err(text: &str) -> SceneError {
    match Scene::from_str(text, FILE) {
        Ok(_) => panic!("scene should be refused:\n{text}"),
        Err(e) => e,
    }
}

/// BASE with the one line `from` replaced by `to` (which may be several lines or empty).
fn base_with(from: &str, to: &str) -> String {
    let n = BASE.lines().filter(|l| *l == from).count();
    assert_eq!(n, 1, "`{from}` must be exactly one line of BASE");
    BASE.lines()
        .map(|l| if l == from { to } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The message of BASE with `from` replaced by `to`; checks it is one line naming the file.
fn message(from: &str, to: &str) -> String {
    let e = err(&base_with(from, to));
    let m = e.to_string();
    assert!(m.starts_with(FILE), "message does not name the file: {m}");
    assert!(!m.contains('\n'), "message is not one line: {m:?}");
    m
}

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// ---------------------------------------------------------------------------------------------
// Valid scenes

#[test]
fn base_scene_parses_with_every_section() {
    let s = ok(BASE);
    assert_eq!(s.source, FILE);
    assert_eq!(s.robot.configuration, Configuration::PR);
    assert_eq!(s.robot.link1.length, 0.2);
    assert_eq!(s.robot.link2.elements, 5);
    assert!(!s.robot.link2.geometric_stiffening);
    assert_eq!(s.robot.payload_mass(), 0.020);
    assert_eq!(s.robot.gravity, Some([0.0, -9.81]));
    let damping = s
        .robot
        .damping
        .as_ref()
        .map(|d| (d.alpha, d.beta, d.joints));
    assert_eq!(damping, Some((0.005, 0.007, true)));
    match &s.drive {
        Some(Drive::Forces { f1, f2 }) => {
            assert_eq!(f1.source(), "0.1*sin(t)");
            assert_eq!(f2.eval_f64(3.0), 0.0);
        }
        other => panic!("expected forces, got {other:?}"),
    }
    let initial = s.initial.as_ref().map(|i| (i.q, i.qd));
    assert_eq!(initial, Some(([0.1, 0.2], [0.0, 0.5])));
}

#[test]
fn minimal_scene_takes_the_defaults() {
    let s = ok(MINIMAL);
    assert_eq!(s.robot.configuration, Configuration::RR);
    assert_eq!(s.robot.elements(), 0);
    assert_eq!(s.robot.joints.alpha0, 0.0);
    assert_eq!(s.robot.joints.beta0, 0.0);
    assert_eq!(s.robot.joints.branch, Branch::Positive);
    assert!(s.robot.payload.is_none() && s.robot.damping.is_none() && s.robot.gravity.is_none());
    assert!(s.trajectory.is_none() && s.solver.is_none());
    assert!(s.drive.is_none() && s.initial.is_none());
}

#[test]
fn optional_keys_take_their_documented_defaults() {
    let text = format!(
        "{MINIMAL}\n[damping]\nbeta = 0.01\n[solver]\nduration = 2\nsteps = 10\n\
         [trajectory]\nkind = \"circle\"\ncenter = [1, 0]\nradius = 1\nomega = 2\n\
         [initial]\nq = [1, 2]\n"
    );
    let s = ok(&text);
    let d = s
        .robot
        .damping
        .as_ref()
        .map(|d| (d.alpha, d.beta, d.joints));
    assert_eq!(d, Some((0.0, 0.01, true)));
    let solver = s.solver.clone().unwrap_or_else(|| Solver::new(0.0, 0));
    assert_eq!(solver, Solver::new(2.0, 10));
    assert_eq!(solver.bisection.epsilon, 1e-6);
    assert_eq!(solver.bisection.kappa, 3.0);
    assert_eq!(solver.bisection.max_iterations, 60);
    assert_eq!(solver.bisection.step4, Step4::RigidDelta);
    assert_eq!(solver.integration.method, Integrator::GeneralizedAlpha);
    assert_eq!(solver.integration.substeps, None);
    assert_eq!(solver.integration.rho_inf, 0.9);
    assert_eq!(solver.horizon.lambda, horizon::DEFAULT_LAMBDA);
    assert_eq!(
        solver.horizon.max_iterations,
        horizon::DEFAULT_MAX_ITERATIONS
    );
    assert_eq!(solver.horizon.pre_actuation, 0.0);
    assert_eq!(
        solver.horizon.regularization,
        horizon::Regularization::Smooth
    );
    assert_eq!(solver.horizon.pre_start, horizon::PreStart::Path);
    assert_eq!(solver.dt(), 0.2);
    let times: Vec<f64> = solver.grid().times().collect();
    assert_eq!(times.len(), 11);
    assert_eq!(times[10], 2.0);
    let phase = match s.trajectory {
        Some(Trajectory::Circle { phase, .. }) => phase,
        ref other => panic!("expected a circle, got {other:?}"),
    };
    assert_eq!(phase, 0.0);
    assert_eq!(s.initial.map(|i| i.qd), Some([0.0, 0.0]));
}

#[test]
fn all_solver_settings_are_read() {
    let text = base_with(
        "max_iterations = 60",
        "max_iterations = 7\nintegrator = \"dopri5\"\nsubsteps = 4\nrho_inf = 0\n\
         step4 = \"rigid-ik\"\nhorizon_lambda = 0.5\nhorizon_max_iterations = 12\n\
         pre_actuation = 0.25\nhorizon_regularization = \"rigid\"\n\
         pre_actuation_start = \"rest\"\nhorizon_substeps = 9\nhorizon_continuation = 3",
    );
    let s = ok(&text).solver.unwrap_or_else(|| Solver::new(0.0, 0));
    assert_eq!(s.bisection.max_iterations, 7);
    assert_eq!(s.bisection.step4, Step4::RigidIk);
    assert_eq!(s.integration.method, Integrator::Dopri5);
    assert_eq!(s.integration.substeps, Some(4));
    assert_eq!(s.integration.rho_inf, 0.0);
    assert_eq!(s.horizon.lambda, 0.5);
    assert_eq!(s.horizon.max_iterations, 12);
    assert_eq!(s.horizon.pre_actuation, 0.25);
    assert_eq!(s.horizon.regularization, horizon::Regularization::Rigid);
    assert_eq!(s.horizon.pre_start, horizon::PreStart::Rest);
    assert_eq!(s.horizon.substeps, Some(9));
    assert_eq!(s.horizon.continuation, 3);
    let ga = base_with("kappa = 3", "kappa = 3\nintegrator = \"generalized-alpha\"");
    let s = ok(&ga).solver.map(|s| s.integration.method);
    assert_eq!(s, Some(Integrator::GeneralizedAlpha));
}

#[test]
fn integers_are_accepted_where_reals_are_expected() {
    let text = base_with("alpha0 = 0.0", "alpha0 = 0")
        .replace("length = 0.8", "length = 1")
        .replace("center = [0.5, 0.0]", "center = [1, 0]");
    let s = ok(&text);
    assert_eq!(s.robot.joints.alpha0, 0.0);
    assert_eq!(s.robot.link2.length, 1.0);
    assert_eq!(s.solver.map(|s| s.bisection.kappa), Some(3.0));
}

#[test]
fn fixed_angles_and_branch_per_configuration() {
    let pp = MINIMAL.replace("\"RR\"", "\"PP\"") + "[joints]\nalpha0 = 0.5\nbeta0 = -0.25\n";
    let s = ok(&pp);
    assert_eq!((s.robot.joints.alpha0, s.robot.joints.beta0), (0.5, -0.25));
    let rr = MINIMAL.to_string() + "[joints]\nbranch = \"negative\"\n";
    assert_eq!(ok(&rr).robot.joints.branch, Branch::Negative);
    let rp = MINIMAL.replace("\"RR\"", "\"RP\"") + "[joints]\nbeta0 = 0.1\n";
    let s = ok(&rp);
    assert_eq!((s.robot.joints.alpha0, s.robot.joints.beta0), (0.0, 0.1));
}

#[test]
fn configuration_properties() {
    use Configuration::*;
    use JointKind::*;
    let table = [
        (RR, Revolute, Revolute, false, false, true),
        (RP, Revolute, Prismatic, false, true, false),
        (PR, Prismatic, Revolute, true, false, true),
        (PP, Prismatic, Prismatic, true, true, false),
    ];
    for (c, j1, j2, a, b, branch) in table {
        assert_eq!((c.joint1(), c.joint2()), (j1, j2), "{c}");
        assert_eq!(
            (c.uses_alpha0(), c.uses_beta0(), c.uses_branch()),
            (a, b, branch),
            "{c}"
        );
        assert_eq!(Configuration::from_name(c.name()), Some(c));
        assert_eq!(c.to_string(), c.name());
    }
    assert_eq!(Configuration::from_name("pr"), None);
}

#[test]
fn expression_trajectory_and_motion_drive() {
    let text = base_with(
        "kind = \"circle\"",
        "kind = \"expr\"\nx = \"0.4 + 0.2*sin(pi*t/3 - pi/2)\"\ny = \"0.2*sin(pi*t/3)\"",
    )
    .replace("center = [0.5, 0.0]\n", "")
    .replace("radius = 0.3\n", "")
    .replace("omega = 1.0\n", "")
    .replace("phase = 0.0\n", "")
    .replace("f1 = \"0.1*sin(t)\"\nf2 = \"0\"", "q1 = 0.25\nq2 = \"t^2\"");
    let s = ok(&text);
    match &s.trajectory {
        Some(Trajectory::Expr {
            x_src, y_src, x, ..
        }) => {
            assert_eq!(x_src, "0.4 + 0.2*sin(pi*t/3 - pi/2)");
            assert_eq!(y_src, "0.2*sin(pi*t/3)");
            assert!((x.eval_f64(0.0) - 0.2).abs() < 1e-15);
        }
        other => panic!("expected expr trajectory, got {other:?}"),
    }
    match &s.drive {
        Some(Drive::Motion { q1, q2 }) => {
            assert_eq!(q1.eval_f64(9.0), 0.25);
            assert_eq!(q2.derivatives(3.0), (9.0, 6.0, 2.0));
        }
        other => panic!("expected motion, got {other:?}"),
    }
}

#[test]
fn table_2_scenes_parse_to_the_papers_values() {
    let dir = manifest().join("golden/scenes");
    let cpr = Scene::from_file(&dir.join("cpr.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cpr.robot.configuration, Configuration::PR);
    assert_eq!((cpr.robot.link1.length, cpr.robot.link1.mass), (0.2, 0.157));
    assert_eq!(cpr.robot.link2.length, 0.8);
    assert_eq!(cpr.robot.link2.mass_per_length, 0.0785);
    assert_eq!(cpr.robot.link2.youngs_modulus, 2e10);
    assert_eq!(cpr.robot.link2.second_moment, 2e-13);
    assert_eq!(cpr.robot.link2.elements, 5);
    assert_eq!(cpr.robot.payload_mass(), 0.020);
    assert_eq!(cpr.robot.joints.alpha0, 0.0);
    assert_eq!(
        cpr.trajectory,
        Some(Trajectory::Circle {
            center: [0.5, 0.0],
            radius: 0.3,
            omega: 1.0,
            phase: 0.0
        })
    );
    let solver = cpr.solver.clone().unwrap_or_else(|| Solver::new(0.0, 0));
    assert_eq!((solver.duration, solver.steps), (4.0, 400));
    assert!(cpr.source.ends_with("cpr.toml"));

    let crp = Scene::from_file(&dir.join("crp.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(crp.robot.configuration, Configuration::RP);
    assert_eq!(crp.robot.link1.mass, 0.226);
    assert_eq!(crp.robot.joints.beta0, 0.0);
    assert_eq!(crp.solver.map(|s| (s.duration, s.steps)), Some((6.0, 600)));
}

#[test]
fn golden_scenes_parse() {
    let dir = manifest().join("golden/scenes");
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut parsed = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "toml") {
            if let Err(e) = Scene::from_file(&path) {
                panic!("{e}");
            }
            parsed += 1;
        }
    }
    assert!(
        parsed >= 4,
        "golden/scenes holds the Table 2, RR and PP scenes"
    );
}

// ---------------------------------------------------------------------------------------------
// Every rule, by its exact message

#[test]
fn missing_required_keys() {
    assert_eq!(
        message("configuration = \"PR\"", ""),
        "bad.toml: missing required key `configuration`"
    );
    assert_eq!(
        message("length = 0.2", ""),
        "bad.toml: missing required key `link1.length`"
    );
    assert_eq!(
        message("youngs_modulus = 2e10", ""),
        "bad.toml: missing required key `link2.youngs_modulus`"
    );
    assert_eq!(
        message("elements = 5", ""),
        "bad.toml: missing required key `link2.elements`"
    );
    let no_link1 = MINIMAL.replace("[link1]\nlength = 0.2\nmass = 0.157\n", "");
    assert_eq!(
        err(&no_link1).to_string(),
        "bad.toml: missing required key `link1`"
    );
    assert_eq!(
        message("mass = 0.020", ""),
        "bad.toml: missing required key `payload.mass`"
    );
    assert_eq!(
        message("kind = \"circle\"", ""),
        "bad.toml: missing required key `trajectory.kind`"
    );
    assert_eq!(
        message("radius = 0.3", ""),
        "bad.toml: missing required key `trajectory.radius`"
    );
    assert_eq!(
        message("steps = 400", ""),
        "bad.toml: missing required key `solver.steps`"
    );
    assert_eq!(
        message("duration = 4.0", ""),
        "bad.toml: missing required key `solver.duration`"
    );
    assert_eq!(
        message("q = [0.1, 0.2]", ""),
        "bad.toml: missing required key `initial.q`"
    );
}

#[test]
fn configuration_must_be_one_of_four() {
    assert_eq!(
        message("configuration = \"PR\"", "configuration = \"XY\""),
        "bad.toml: key `configuration`: unknown configuration \"XY\"; allowed: RR, RP, PR, PP"
    );
    assert_eq!(
        message("configuration = \"PR\"", "configuration = 3"),
        "bad.toml: key `configuration`: expected a string, found an integer (3)"
    );
}

#[test]
fn unknown_keys_at_every_level() {
    assert_eq!(
        message("length = 0.8", "lenght = 0.8"),
        "bad.toml: unknown key `link2.lenght` (allowed here: length, mass_per_length, \
         youngs_modulus, second_moment, elements, geometric_stiffening, hub)"
    );
    assert_eq!(
        message("gravity = [0.0, -9.81]", "[foo]\nbar = 1"),
        "bad.toml: unknown key `foo` (allowed here: configuration, link1, link2, payload, \
         joints, damping, gravity, trajectory, solver, drive, initial)"
    );
    assert_eq!(
        message("gravity = [0.0, -9.81]", "gravitation = [0.0, -9.81]")
            .split(" (")
            .next(),
        Some("bad.toml: unknown key `gravitation`")
    );
    let nested = message("elements = 5", "elements = 5\n[link2.extra]\na = 1");
    assert!(
        nested.starts_with("bad.toml: unknown key `link2.extra` ("),
        "{nested}"
    );
    let solver = message("kappa = 3", "kappa = 3\ntolerance = 1");
    assert!(
        solver.starts_with("bad.toml: unknown key `solver.tolerance` ("),
        "{solver}"
    );
    let drive = message("f2 = \"0\"", "f2 = \"0\"\nf3 = \"1\"");
    assert!(
        drive.starts_with("bad.toml: unknown key `drive.f3` ("),
        "{drive}"
    );
    // a quoted key with a line break stays on one line
    let quoted = message("mass = 0.157", "mass = 0.157\n\"a\\nb\" = 1");
    assert!(
        quoted.starts_with("bad.toml: unknown key `link1.\"a\\nb\"` ("),
        "{quoted}"
    );
}

/// `link2.hub` (SPEC §1): `"aligned"` (default) or `"nodes"`, for a P joint 2 only; an R joint 2
/// has the node clamp at the joint and refuses the key.
#[test]
fn hub_model_key() {
    let rp = MINIMAL.replace("\"RR\"", "\"RP\"");
    assert_eq!(ok(&rp).robot.link2.hub, flexlink::robot::Hub::Aligned);
    let nodes = rp.replace("elements = 0", "elements = 0\nhub = \"nodes\"");
    assert_eq!(ok(&nodes).robot.link2.hub, flexlink::robot::Hub::Nodes);
    let aligned = rp.replace("elements = 0", "elements = 0\nhub = \"aligned\"");
    assert_eq!(ok(&aligned).robot.link2.hub, flexlink::robot::Hub::Aligned);
    assert_eq!(ok(MINIMAL).robot.link2.hub, flexlink::robot::Hub::Nodes);
    assert_eq!(
        err(&MINIMAL.replace("elements = 0", "elements = 0\nhub = \"aligned\"")).to_string(),
        "bad.toml: key `link2.hub` is not used by configuration RR"
    );
    let bad = err(&rp.replace("elements = 0", "elements = 0\nhub = \"moving\"")).to_string();
    assert!(
        bad.starts_with("bad.toml: key `link2.hub`") && bad.contains("aligned"),
        "{bad}"
    );
}

#[test]
fn keys_the_configuration_does_not_use() {
    assert_eq!(
        message("alpha0 = 0.0", "alpha0 = 0.0\nbeta0 = 0.0"),
        "bad.toml: key `joints.beta0` is not used by configuration PR"
    );
    let rr = MINIMAL.to_string() + "[joints]\nalpha0 = 0\n";
    assert_eq!(
        err(&rr).to_string(),
        "bad.toml: key `joints.alpha0` is not used by configuration RR"
    );
    let rp = MINIMAL.replace("\"RR\"", "\"RP\"") + "[joints]\nbeta0 = 0\nbranch = \"positive\"\n";
    assert_eq!(
        err(&rp).to_string(),
        "bad.toml: key `joints.branch` is not used by configuration RP"
    );
    let e = err(&(MINIMAL.replace("\"RR\"", "\"RP\"") + "[joints]\nalpha0 = 1\n"));
    assert!(matches!(
        e,
        SceneError::NotUsed { configuration: Configuration::RP, ref key, .. } if key == "joints.alpha0"
    ));
}

#[test]
fn wrong_types() {
    assert_eq!(
        message("length = 0.8", "length = \"0.8\""),
        "bad.toml: key `link2.length`: expected a number, found a string (\"0.8\")"
    );
    assert_eq!(
        message("elements = 5", "elements = 5.0"),
        "bad.toml: key `link2.elements`: expected an integer, found a float (5)"
    );
    assert_eq!(
        message("steps = 400", "steps = 400.5"),
        "bad.toml: key `solver.steps`: expected an integer, found a float (400.5)"
    );
    assert_eq!(
        message("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81, 0.0]"),
        "bad.toml: key `gravity`: expected an array of 2 numbers, found an array of 3 values"
    );
    assert_eq!(
        message("gravity = [0.0, -9.81]", "gravity = -9.81"),
        "bad.toml: key `gravity`: expected an array of 2 numbers, found a float (-9.81)"
    );
    assert_eq!(
        message("center = [0.5, 0.0]", "center = [0.5, \"0\"]"),
        "bad.toml: key `trajectory.center[1]`: expected a number, found a string (\"0\")"
    );
    assert_eq!(
        message("joints = true", "joints = \"yes\""),
        "bad.toml: key `damping.joints`: expected a boolean (true or false), found a string (\"yes\")"
    );
    assert_eq!(
        message("geometric_stiffening = false", "geometric_stiffening = 0"),
        "bad.toml: key `link2.geometric_stiffening`: expected a boolean (true or false), found an integer (0)"
    );
    let section = MINIMAL.replace("[link1]\nlength = 0.2\nmass = 0.157\n", "link1 = 3\n");
    assert_eq!(
        err(&section).to_string(),
        "bad.toml: key `link1`: expected a table (section), found an integer (3)"
    );
    assert_eq!(
        message("f1 = \"0.1*sin(t)\"", "f1 = [1, 2]"),
        "bad.toml: key `drive.f1`: expected an expression in t (a string) or a number, found an array of 2 values"
    );
    let long = message(
        "branch = \"positive\"",
        &format!("branch = {:?}", "p".repeat(40)),
    );
    assert!(
        long.contains(&format!("unknown branch \"{}\"", "p".repeat(40))),
        "{long}"
    );
    let dt = message("duration = 4.0", "duration = 1979-05-27");
    assert_eq!(
        dt,
        "bad.toml: key `solver.duration`: expected a number, found a datetime"
    );
}

#[test]
fn non_physical_values() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "length = 0.8",
            "length = -0.8",
            "bad.toml: key `link2.length`: must be > 0 (got -0.8)",
        ),
        (
            "length = 0.2",
            "length = 0",
            "bad.toml: key `link1.length`: must be > 0 (got 0)",
        ),
        (
            "mass = 0.157",
            "mass = -1",
            "bad.toml: key `link1.mass`: must be >= 0 (got -1)",
        ),
        (
            "mass_per_length = 0.0785",
            "mass_per_length = 0.0",
            "bad.toml: key `link2.mass_per_length`: must be > 0 (got 0)",
        ),
        (
            "youngs_modulus = 2e10",
            "youngs_modulus = -2e10",
            "bad.toml: key `link2.youngs_modulus`: must be > 0 (got -20000000000)",
        ),
        (
            "second_moment = 2e-13",
            "second_moment = 0",
            "bad.toml: key `link2.second_moment`: must be > 0 (got 0)",
        ),
        (
            "elements = 5",
            "elements = 401",
            "bad.toml: key `link2.elements`: must be <= 400 (larger than is sane) (got 401)",
        ),
        (
            "elements = 5",
            "elements = -1",
            "bad.toml: key `link2.elements`: must be >= 0 (got -1)",
        ),
        (
            "youngs_modulus = 2e10",
            "youngs_modulus = nan",
            "bad.toml: key `link2.youngs_modulus`: must be finite (got NaN)",
        ),
        (
            "alpha0 = 0.0",
            "alpha0 = inf",
            "bad.toml: key `joints.alpha0`: must be finite (got inf)",
        ),
        (
            "gravity = [0.0, -9.81]",
            "gravity = [0.0, -inf]",
            "bad.toml: key `gravity[1]`: must be finite (got -inf)",
        ),
        (
            "mass = 0.020",
            "mass = -0.02",
            "bad.toml: key `payload.mass`: must be >= 0 (got -0.02)",
        ),
        (
            "alpha = 0.005",
            "alpha = -0.005",
            "bad.toml: key `damping.alpha`: must be >= 0 (got -0.005)",
        ),
        (
            "beta = 0.007",
            "beta = -1e-3",
            "bad.toml: key `damping.beta`: must be >= 0 (got -0.001)",
        ),
        (
            "radius = 0.3",
            "radius = 0",
            "bad.toml: key `trajectory.radius`: must be > 0 (got 0)",
        ),
        (
            "omega = 1.0",
            "omega = nan",
            "bad.toml: key `trajectory.omega`: must be finite (got NaN)",
        ),
        (
            "duration = 4.0",
            "duration = 0",
            "bad.toml: key `solver.duration`: must be > 0 (got 0)",
        ),
        (
            "steps = 400",
            "steps = 0",
            "bad.toml: key `solver.steps`: must be >= 1 (got 0)",
        ),
        (
            "steps = 400",
            "steps = 100000000",
            "bad.toml: key `solver.steps`: must be <= 10000000 (larger than is sane) (got 100000000)",
        ),
        (
            "epsilon = 1e-6",
            "epsilon = 0",
            "bad.toml: key `solver.epsilon`: must be > 0 (got 0)",
        ),
        (
            "kappa = 3",
            "kappa = -3",
            "bad.toml: key `solver.kappa`: must be > 0 (got -3)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 0",
            "bad.toml: key `solver.max_iterations`: must be >= 1 (got 0)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 60\nsubsteps = 0",
            "bad.toml: key `solver.substeps`: must be >= 1 (got 0)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 60\nrho_inf = 1.5",
            "bad.toml: key `solver.rho_inf`: must be in [0, 1] (got 1.5)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 60\nhorizon_lambda = -1",
            "bad.toml: key `solver.horizon_lambda`: must be >= 0 (got -1)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 60\nhorizon_max_iterations = 0",
            "bad.toml: key `solver.horizon_max_iterations`: must be >= 1 (got 0)",
        ),
        (
            "max_iterations = 60",
            "max_iterations = 60\npre_actuation = -0.5",
            "bad.toml: key `solver.pre_actuation`: must be >= 0 (got -0.5)",
        ),
        (
            "q = [0.1, 0.2]",
            "q = [nan, 0.2]",
            "bad.toml: key `initial.q[0]`: must be finite (got NaN)",
        ),
    ];
    for (from, to, want) in cases {
        assert_eq!(message(from, to), *want, "{from} -> {to}");
        let e = err(&base_with(from, to));
        assert!(matches!(e, SceneError::NonPhysical { .. }), "{e:?}");
        assert_eq!(e.file(), FILE);
    }
    // 0 elements is the rigid robot, a massless link 1 and payload are allowed
    ok(&base_with("elements = 5", "elements = 0"));
    ok(&base_with("mass = 0.157", "mass = 0"));
    ok(&base_with("mass = 0.020", "mass = 0"));
    ok(&base_with("elements = 5", "elements = 400"));
}

#[test]
fn choices_list_what_is_allowed() {
    assert_eq!(
        message("branch = \"positive\"", "branch = \"up\""),
        "bad.toml: key `joints.branch`: unknown branch \"up\"; allowed: positive, negative"
    );
    assert_eq!(
        message("kind = \"circle\"", "kind = \"spiral\""),
        "bad.toml: key `trajectory.kind`: unknown trajectory kind \"spiral\"; allowed: circle, expr"
    );
    assert_eq!(
        message("kappa = 3", "kappa = 3\nintegrator = \"euler\""),
        "bad.toml: key `solver.integrator`: unknown integrator \"euler\"; allowed: generalized-alpha, dopri5"
    );
    assert_eq!(
        message("kappa = 3", "kappa = 3\nstep4 = \"literal\""),
        "bad.toml: key `solver.step4`: unknown step-4 reading \"literal\"; allowed: rigid-delta, rigid-ik"
    );
}

#[test]
fn trajectory_kinds_take_only_their_keys() {
    assert_eq!(
        message("phase = 0.0", "phase = 0.0\nx = \"t\""),
        "bad.toml: key `trajectory.x`: is not used by trajectory kind \"circle\" \
         (its keys: kind, center, radius, omega, phase)"
    );
    assert_eq!(
        message("kind = \"circle\"", "kind = \"expr\"\nx = \"t\"\ny = \"t\""),
        "bad.toml: key `trajectory.center`: is not used by trajectory kind \"expr\" (its keys: kind, x, y)"
    );
    let expr = "[trajectory]\nkind = \"expr\"\nx = \"t\"\n";
    assert_eq!(
        err(&format!("{MINIMAL}{expr}")).to_string(),
        "bad.toml: missing required key `trajectory.y`"
    );
}

#[test]
fn bad_expressions_name_the_key() {
    let traj = "[trajectory]\nkind = \"expr\"\nx = \"sin(t\"\ny = \"t\"\n";
    assert_eq!(
        err(&format!("{MINIMAL}{traj}")).to_string(),
        "bad.toml: key `trajectory.x`: bad expression: unbalanced parentheses: `(` at column 4 is never closed"
    );
    let traj = "[trajectory]\nkind = \"expr\"\nx = \"t\"\ny = \"2*s\"\n";
    assert_eq!(
        err(&format!("{MINIMAL}{traj}")).to_string(),
        "bad.toml: key `trajectory.y`: bad expression: unknown identifier `s` at column 3 \
         (the variable is `t`, the constant `pi`)"
    );
    assert_eq!(
        message("f2 = \"0\"", "f2 = \"\""),
        "bad.toml: key `drive.f2`: bad expression: empty expression"
    );
    let e = err(&base_with("f2 = \"0\"", "f2 = \"t +\""));
    assert!(matches!(e, SceneError::BadExpression { ref key, .. } if key == "drive.f2"));
    // a multi-line TOML string with a bad character still gives one line
    let m = message("f2 = \"0\"", "f2 = \"\"\"t\n+\n#\"\"\"");
    assert_eq!(
        m,
        "bad.toml: key `drive.f2`: bad expression: unexpected character '#' at column 5"
    );
}

#[test]
fn drives_give_forces_or_motions_never_both() {
    assert_eq!(
        message("f2 = \"0\"", "f2 = \"0\"\nq1 = \"t\""),
        "bad.toml: key `drive.q1`: cannot be combined with `drive.f1`: a drive gives either \
         forces f1, f2 or motions q1, q2"
    );
    assert_eq!(
        message("f2 = \"0\"", ""),
        "bad.toml: missing required key `drive.f2`"
    );
    let motion = message("f1 = \"0.1*sin(t)\"", "q2 = \"t\"");
    assert_eq!(
        motion,
        "bad.toml: key `drive.q2`: cannot be combined with `drive.f2`: a drive gives either \
         forces f1, f2 or motions q1, q2"
    );
    let only_q2 = format!("{MINIMAL}[drive]\nq2 = \"t\"\n");
    assert_eq!(
        err(&only_q2).to_string(),
        "bad.toml: missing required key `drive.q1`"
    );
    let empty = format!("{MINIMAL}[drive]\n");
    assert_eq!(
        err(&empty).to_string(),
        "bad.toml: key `drive`: must give either forces `f1`, `f2` or motions `q1`, `q2`"
    );
}

#[test]
fn toml_syntax_errors_are_one_line_with_position() {
    let e = err("configuration = \"PR\"\n[link1]\nlength = = 3\n");
    let m = e.to_string();
    assert!(matches!(e, SceneError::Toml { line: 3, .. }), "{e:?}");
    assert!(m.starts_with("bad.toml:3:"), "{m}");
    assert!(m.contains("TOML syntax error"), "{m}");
    assert!(!m.contains('\n'), "{m:?}");
    let dup = err("configuration = \"PR\"\nconfiguration = \"RR\"\n").to_string();
    assert!(
        dup.starts_with("bad.toml:2:") && !dup.contains('\n'),
        "{dup}"
    );
}

#[test]
fn unreadable_file_names_the_path() {
    let path = Path::new("/nonexistent/dir/scene.toml");
    let e = Scene::from_file(path).err();
    let m = e.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        m.starts_with("/nonexistent/dir/scene.toml: cannot read the file: "),
        "{m}"
    );
    assert!(!m.contains('\n'));
}

#[test]
fn errors_from_files_name_the_path() {
    let path = common::temp_text("negative.toml", &base_with("length = 0.8", "length = -0.8"));
    let m = Scene::from_file(&path).err().map(|e| e.to_string());
    assert_eq!(
        m,
        Some(format!(
            "{}: key `link2.length`: must be > 0 (got -0.8)",
            path.display()
        ))
    );
}

#[test]
fn error_accessors() {
    let e = err(&base_with("length = 0.8", "length = -0.8"));
    assert_eq!(e.file(), FILE);
    assert_eq!(e.key(), Some("link2.length"));
    let e = err("= broken");
    assert_eq!(e.key(), None);
}

// ---------------------------------------------------------------------------------------------
// Properties: no input panics; every error is one line naming the file; Ok scenes hold the rules

/// The BASE scene as (section, key, value) entries; section "" is the top level.
fn base_entries() -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut section = String::new();
    for line in BASE.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            section = name.to_string();
        } else if let Some((k, v)) = line.split_once(" = ") {
            out.push((section.clone(), k.to_string(), v.to_string()));
        }
    }
    out
}

const SECTIONS: &[&str] = &[
    "",
    "link1",
    "link2",
    "payload",
    "joints",
    "damping",
    "trajectory",
    "solver",
    "drive",
    "initial",
    "foo",
    "link2.extra",
];
const KEYS: &[&str] = &[
    "configuration",
    "gravity",
    "length",
    "mass",
    "mass_per_length",
    "youngs_modulus",
    "second_moment",
    "elements",
    "geometric_stiffening",
    "alpha0",
    "beta0",
    "branch",
    "alpha",
    "beta",
    "joints",
    "kind",
    "center",
    "radius",
    "omega",
    "phase",
    "x",
    "y",
    "duration",
    "steps",
    "epsilon",
    "kappa",
    "max_iterations",
    "integrator",
    "substeps",
    "rho_inf",
    "step4",
    "horizon_lambda",
    "horizon_max_iterations",
    "pre_actuation",
    "f1",
    "f2",
    "q1",
    "q2",
    "q",
    "qd",
    "lenght",
    "\"a b\"",
    "link1",
];
const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.5",
    "-0.8",
    "1e-3",
    "2e10",
    "400",
    "401",
    "100000000000",
    "nan",
    "inf",
    "-inf",
    "true",
    "false",
    "\"PR\"",
    "\"RR\"",
    "\"RP\"",
    "\"PP\"",
    "\"positive\"",
    "\"negative\"",
    "\"circle\"",
    "\"expr\"",
    "\"sin(t)\"",
    "\"sin(t\"",
    "\"t^2 + min(t, 1)\"",
    "\"\"",
    "\"dopri5\"",
    "\"rigid-delta\"",
    "[0.5, 0.0]",
    "[1, 2, 3]",
    "[]",
    "[\"a\", 1]",
    "[nan, 1]",
    "{ a = 1 }",
    "1979-05-27",
    "[[1, 2], [3, 4]]",
];

/// Renders entries as TOML, grouping keys by section (a later entry replaces an earlier one).
fn render(entries: &[(String, String, String)]) -> String {
    let mut sections: BTreeMap<&str, BTreeMap<&str, &str>> = BTreeMap::new();
    for (s, k, v) in entries {
        sections.entry(s).or_default().insert(k, v);
    }
    let mut out = String::new();
    for (s, keys) in &sections {
        if !s.is_empty() {
            out.push_str(&format!("[{s}]\n"));
        }
        for (k, v) in keys {
            out.push_str(&format!("{k} = {v}\n"));
        }
    }
    out
}

/// BASE with a few entries dropped or given another value, plus a few inserted entries.
fn mutated_scene() -> impl Strategy<Value = String> {
    let n = base_entries().len();
    // (entry, None = drop it | Some(value) = replace its value)
    let edit = (0..n, prop::option::weighted(0.7, 0..VALUES.len()));
    let insert = (0..SECTIONS.len(), 0..KEYS.len(), 0..VALUES.len());
    (
        prop::collection::vec(edit, 0..4),
        prop::collection::vec(insert, 0..3),
    )
        .prop_map(|(edits, inserts)| {
            let mut entries: Vec<Option<(String, String, String)>> =
                base_entries().into_iter().map(Some).collect();
            for (i, value) in edits {
                match value {
                    None => entries[i] = None,
                    Some(v) => {
                        if let Some(entry) = entries[i].as_mut() {
                            entry.2 = VALUES[v].to_string();
                        }
                    }
                }
            }
            let mut entries: Vec<_> = entries.into_iter().flatten().collect();
            for (s, k, v) in inserts {
                entries.push((SECTIONS[s].into(), KEYS[k].into(), VALUES[v].into()));
            }
            render(&entries)
        })
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match Scene::from_str(text, FILE) {
        Ok(s) => {
            // what validation promises
            prop_assert!(s.robot.link1.length > 0.0 && s.robot.link1.length.is_finite());
            prop_assert!(s.robot.link1.mass >= 0.0 && s.robot.link1.mass.is_finite());
            prop_assert!(s.robot.link2.length > 0.0 && s.robot.link2.length.is_finite());
            prop_assert!(s.robot.link2.mass_per_length > 0.0 && s.robot.link2.youngs_modulus > 0.0);
            prop_assert!(s.robot.link2.second_moment > 0.0 && s.robot.link2.elements <= 400);
            prop_assert!(s.robot.payload_mass() >= 0.0);
            prop_assert!(s.robot.joints.alpha0 == 0.0 || s.robot.configuration.uses_alpha0());
            prop_assert!(s.robot.joints.beta0 == 0.0 || s.robot.configuration.uses_beta0());
            if let Some(solver) = &s.solver {
                prop_assert!(solver.duration > 0.0 && solver.steps >= 1);
                prop_assert!(solver.bisection.epsilon > 0.0 && solver.bisection.kappa > 0.0);
                prop_assert!(solver.bisection.max_iterations >= 1);
                prop_assert!(solver.integration.substeps.is_none_or(|k| k >= 1));
                prop_assert!((0.0..=1.0).contains(&solver.integration.rho_inf));
            }
            if let Some(Trajectory::Circle { radius, .. }) = &s.trajectory {
                prop_assert!(*radius > 0.0);
            }
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.starts_with(FILE), "does not name the file: {m}");
            prop_assert!(
                !m.contains('\n') && !m.contains('\r'),
                "not one line: {m:?}"
            );
            prop_assert_eq!(e.file(), FILE);
        }
    }
    Ok(())
}

/// A fixed seed, so runs repeat; `PROPTEST_RNG_SEED` overrides it and `PROPTEST_CASES` sets
/// the number of cases.
fn config() -> ProptestConfig {
    let config = ProptestConfig::default();
    let rng_seed = match config.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x5ce_2e5),
        seed => seed,
    };
    ProptestConfig { rng_seed, ..config }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        check(&text)?;
    }

    #[test]
    fn toml_like_text_never_panics(text in "([a-z_0-9]{1,8} = [-0-9a-z\"\\[\\]., ]{0,12}\n|\\[[a-z0-9.]{1,8}\\]\n){0,12}") {
        check(&text)?;
    }

    #[test]
    fn mutated_scenes_never_panic(text in mutated_scene()) {
        check(&text)?;
    }
}

#[test]
fn the_mutation_strategy_starts_from_a_valid_scene() {
    ok(&render(&base_entries()));
}

/// A scene file that is not UTF-8 names the file, the line and column and the byte offset of
/// the first invalid byte (counted by hand: line 1 is 21 bytes with its newline, then `# caf`).
#[test]
fn invalid_utf8_names_file_line_and_offset() {
    let dir = std::env::temp_dir().join(format!("flexlink-utf8-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("latin1.toml");
    std::fs::write(&path, b"configuration = \"RR\"\n# caf\xe9\n").unwrap_or_else(|e| panic!("{e}"));
    let m = Scene::from_file(&path).err().map(|e| e.to_string());
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        m,
        Some(format!(
            "{}:2:6: the file is not valid UTF-8: byte 0xe9 at byte offset 26",
            path.display()
        ))
    );
}
