//! The stability suite (issue 7): each scene of `golden/scenes/extreme/` either completes with
//! finite output or stops with the diagnostic of its expected kind, naming the time; none
//! panics, none writes NaN. Each case is run through the library ([`flexlink::suite`]) and
//! through the binary (`flexlink inverse` for a trajectory, `flexlink simulate` for a drive),
//! whose exit code must agree with the library's outcome and whose CSV must be finite.
//!
//! The expected kinds are physical, not digits: where the paper's algorithm diverges, either
//! of its two stop tests (deflection beyond L2, tip farther from the path than the reach) may
//! fire first, or with a prismatic joint 2 the hub may run off the link first; all are accepted.

mod common;

use common::{bin, golden, temp_dir, temp_file};
use flexlink::suite::{CaseOutcome, CaseResult, run_case};
use std::path::PathBuf;

/// The paper's algorithm ran away: either stop test, or (P joint 2) the hub sliding off the
/// end of link 2 on the way.
const RAN_AWAY: &[&str] = &["diverged", "lost-path", "out-of-link"];

/// A scene of `golden/scenes/extreme/`.
fn case(name: &str) -> PathBuf {
    golden(&format!("extreme/{name}.toml"))
}

/// `None`: must complete; `Some(kinds)`: must stop with one of them.
type Expect = Option<&'static [&'static str]>;

fn assert_outcome(r: &CaseResult, expect: Expect) {
    assert!(r.finite, "{} {}: non-finite output", r.case, r.run);
    assert!(r.max_error.is_finite(), "{} {}", r.case, r.run);
    match (&r.outcome, expect) {
        (CaseOutcome::Ok, None) => {}
        // Completes with its error reported: a forward run whose energy balance shows the step
        // does not resolve the motion (the suite's table says so, naming the time).
        (CaseOutcome::Unresolved { message }, None) if r.run == "simulate" => {
            assert!(message.contains("at t = "), "names the time: {message}");
            assert!(
                !message.contains('\n') && !message.contains("NaN"),
                "{message}"
            );
        }
        (CaseOutcome::Stopped { kind, message }, Some(kinds)) => {
            assert!(
                kinds.contains(&kind.as_str()),
                "{} {}: stopped with `{kind}` ({message}), expected one of {kinds:?}",
                r.case,
                r.run
            );
            assert!(message.contains("t = "), "names the time: {message}");
            assert!(!message.contains('\n'), "one line: {message}");
            assert!(!message.contains("NaN"), "{message}");
        }
        (o, e) => panic!("{} {}: outcome {o:?}, expected {e:?}", r.case, r.run),
    }
}

/// Runs the binary on the case and checks exit code, stderr and CSV.
fn binary(name: &str, run: &str, ok: bool) {
    let csv = temp_file(&format!("{name}-{run}.csv"));
    // The suite runs the paper's algorithm.
    let solver: &[&str] = if run == "inverse" {
        &["--solver", "bisection"]
    } else {
        &[]
    };
    let out = bin()
        .arg(run)
        .args(solver)
        .arg(case(name))
        .arg("-o")
        .arg(&csv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert_eq!(
        out.status.success(),
        ok,
        "{name} {run}: exit code; stderr {err}"
    );
    if !ok {
        let errors: Vec<&str> = err.lines().filter(|l| l.contains("error")).collect();
        assert_eq!(errors.len(), 1, "{name}: one error line: {err}");
        assert!(errors[0].contains("t = "), "{name}: names the time: {err}");
    }
    if let Ok(text) = std::fs::read_to_string(&csv) {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        assert!(header.starts_with("t,q1,q2"), "{name}: header {header}");
        for l in lines {
            for cell in l.split(',') {
                let x: f64 = cell
                    .parse()
                    .unwrap_or_else(|_| panic!("{name}: cell {cell}"));
                assert!(x.is_finite(), "{name}: non-finite {cell} in {l}");
            }
        }
    } else {
        // Only a run that stops before its first row (the IK at setup) writes no file.
        assert!(!ok, "{name}: no CSV written");
    }
}

/// Library and binary; `inverse`, `simulate`: the expected outcome of each run the suite makes.
fn check(name: &str, inverse: Option<Expect>, simulate: Expect) {
    let results = run_case(&case(name));
    let mut runs = results.iter();
    if let Some(expect) = inverse {
        let r = runs.next().unwrap();
        assert_eq!(r.run, "inverse");
        assert_outcome(r, expect);
        binary(name, "inverse", expect.is_none());
    }
    let r = runs.next().unwrap();
    assert_eq!(r.run, "simulate");
    assert_outcome(r, simulate);
    if inverse.is_none() {
        binary(name, "simulate", simulate.is_none());
    }
    assert!(runs.next().is_none());
}

#[test]
fn stiff_completes() {
    check("stiff", Some(None), None);
}

#[test]
fn very_flexible() {
    check("flexible", Some(Some(RAN_AWAY)), None);
}

#[test]
fn heavy_payload() {
    check("heavy_payload", Some(Some(RAN_AWAY)), None);
}

#[test]
fn no_payload() {
    check("no_payload", Some(Some(RAN_AWAY)), None);
}

#[test]
fn no_damping() {
    check("no_damping", Some(Some(RAN_AWAY)), None);
}

#[test]
fn fast() {
    check("fast", Some(Some(RAN_AWAY)), None);
}

#[test]
fn d2_reaching_zero() {
    check("d2_zero", Some(Some(RAN_AWAY)), None);
}

#[test]
fn d2_reaching_l2_on_the_path() {
    // The flexible tip overshoots the path's d2 = L2 start: the hub runs out of link.
    check("d2_full", Some(Some(&["out-of-link"])), None);
}

#[test]
fn d2_pushed_past_l2() {
    check("d2_push", None, Some(&["out-of-link"]));
}

#[test]
fn rr_near_stretched_pose() {
    check("rr_stretched", Some(Some(RAN_AWAY)), None);
}

#[test]
fn point_outside_the_workspace() {
    check("outside", Some(Some(&["ik"])), Some(&["ik"]));
    // The message names the time the path leaves the workspace: asin(1/3) = 0.3398 s, the
    // first grid time after it 0.34 s.
    let r = &run_case(&case("outside"))[0];
    let CaseOutcome::Stopped { message, .. } = &r.outcome else {
        panic!("stops")
    };
    assert!(message.contains("t = 0.34 s") && message.contains("outside the workspace"));
}

#[test]
fn suite_command_survives_a_bad_scene() {
    let dir = temp_dir();
    std::fs::copy(case("d2_push"), dir.join("a_push.toml")).unwrap();
    std::fs::write(dir.join("b_bad.toml"), "configuration = \"XX\"\n").unwrap();
    let out = bin().arg("suite").arg(&dir).output().unwrap();
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains(
            "| a_push | simulate | stopped (out-of-link): the hub ran out of link at t = "
        )
    );
    assert!(
        table.contains("| b_bad | load | stopped (scene): "),
        "{table}"
    );
    assert!(!table.contains("NaN"));
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = bin().arg("suite").arg(&empty).output().unwrap();
    assert!(!out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}

/// A scene named with `|` or a line end keeps its table whole: each row has the table's six
/// cells (seven unescaped `|`), the name shown as it is.
#[test]
fn suite_table_keeps_its_rows_whatever_the_names() {
    let dir = temp_dir().join("names");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("x|y.toml"), "configuration = \"XX\"\n").unwrap();
    std::fs::write(dir.join("a\nb.toml"), "configuration = \"XX\"\n").unwrap();
    let out = bin().arg("suite").arg(&dir).output().unwrap();
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 4, "{table}");
    for l in &lines {
        let bars = l.replace("\\|", "").matches('|').count();
        assert_eq!(bars, 7, "{l}");
    }
    assert!(table.contains("| x\\|y | load |"), "{table}");
    assert!(table.contains("| a b | load |"), "{table}");
}
