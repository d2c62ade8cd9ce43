//! The command line as a user scripts it (SPEC §4): names, keys, sizes, exit codes, one-line
//! errors. Numbers are checked against the library's independent reference path.

#[path = "../common/mod.rs"]
mod common;

mod hostile;
mod outputs;

use common::{bin, golden, temp_text};
use flexlink::model::Model;
use flexlink::scene::Scene;
use serde_json::Value;
use std::process::Command;

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn run_err(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(!out.status.success(), "should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// The state the tests evaluate: d2 chosen so the hub clamps `clamped` nodes of 5.
fn state_json(dofs: usize, q2: f64) -> String {
    let q: Vec<f64> = (0..dofs)
        .map(|i| match i {
            0 => 0.4,
            1 => q2,
            _ => 0.01 * (i as f64).sin(),
        })
        .collect();
    let qd: Vec<f64> = (0..dofs).map(|i| 0.3 * (i as f64 + 1.0).cos()).collect();
    serde_json::json!({"q": q, "qd": qd}).to_string()
}

#[test]
fn matrices_json_has_spec_keys_and_matches_reference() {
    for (scene, q2s) in [
        ("cpr.toml", vec![0.7]),
        ("crp.toml", vec![0.05, 0.33, 0.48, 0.8]),
    ] {
        let path = golden(scene);
        let model = Model::from_robot(&Scene::from_file(&path).unwrap().robot).unwrap();
        for q2 in q2s {
            let st = temp_text(&format!("state-{scene}-{q2}.json"), &state_json(14, q2));
            let out = run_ok(bin().args(["matrices"]).arg(&path).arg("--state").arg(&st));
            let v: Value = serde_json::from_str(&out).unwrap();
            for key in ["dofs", "active", "M", "K", "D", "coriolis", "tip"] {
                assert!(v.get(key).is_some(), "key {key}");
            }
            assert_eq!(v["dofs"].as_array().unwrap().len(), 14);
            assert_eq!(v["M"].as_array().unwrap().len(), 14);
            let st_v: Value = serde_json::from_str(&state_json(14, q2)).unwrap();
            let q: Vec<f64> = serde_json::from_value(st_v["q"].clone()).unwrap();
            let qd: Vec<f64> = serde_json::from_value(st_v["qd"].clone()).unwrap();
            let m_ref = model.mass_matrix_reference(&q);
            let c_ref = model.coriolis_reference(&q, &qd);
            let m: Vec<Vec<f64>> = serde_json::from_value(v["M"].clone()).unwrap();
            let c: Vec<f64> = serde_json::from_value(v["coriolis"].clone()).unwrap();
            let scale = m_ref.abs().max();
            for i in 0..14 {
                for k in 0..14 {
                    assert!((m[i][k] - m_ref[(i, k)]).abs() <= 1e-12 * scale);
                }
                assert!((c[i] - c_ref[i]).abs() <= 1e-12 * scale);
            }
            // Active set: joints plus the nodes outside the hub (le = 0.16 m).
            let active: Vec<usize> = serde_json::from_value(v["active"].clone()).unwrap();
            let clamped_nodes = if scene == "cpr.toml" {
                1
            } else {
                (0..=5)
                    .filter(|&k| k as f64 * 0.16 <= 0.8 - q2 + 1e-12)
                    .count()
            };
            let mut want = vec![0, 1];
            want.extend(2 + 2 * clamped_nodes..14);
            assert_eq!(active, want, "{scene} q2 = {q2}");
        }
    }
}

#[test]
fn check_lists_included_and_left_out_terms() {
    let text = run_ok(bin().arg("check").arg(golden("cpr.toml")));
    for needle in [
        "PR",
        "u12",
        "payload",
        "Rayleigh",
        "gravity",
        "moving boundary",
    ] {
        assert!(text.contains(needle), "{needle} in {text}");
    }
    let json: Value = serde_json::from_str(&run_ok(
        bin().arg("check").arg(golden("crp.toml")).arg("--json"),
    ))
    .unwrap();
    assert_eq!(json["configuration"], "RP");
    assert_eq!(json["dofs"], 14);
    let rigid = temp_text(
        "rigid.toml",
        "configuration = \"RR\"\n[link1]\nlength = 0.5\nmass = 1.0\n[link2]\nlength = 0.5\nmass_per_length = 1.0\nyoungs_modulus = 1e9\nsecond_moment = 1e-10\nelements = 0\n",
    );
    let json: Value =
        serde_json::from_str(&run_ok(bin().arg("check").arg(&rigid).arg("--json"))).unwrap();
    assert_eq!(json["dofs"], 2);
    let left: Vec<String> = json["left_out"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["term"].as_str().unwrap().to_string())
        .collect();
    for term in ["elastic coordinates", "payload", "damping", "gravity"] {
        assert!(
            left.iter().any(|t| t.contains(term)),
            "{term} left out: {left:?}"
        );
    }
}

#[test]
fn modes_json_ascending_and_hz() {
    let v: Value =
        serde_json::from_str(&run_ok(bin().arg("modes").arg(golden("cpr.toml")))).unwrap();
    let w: Vec<f64> = serde_json::from_value(v["omega"].clone()).unwrap();
    let hz: Vec<f64> = serde_json::from_value(v["hz"].clone()).unwrap();
    assert_eq!(w.len(), 10);
    assert!(w.windows(2).all(|p| p[0] < p[1]));
    for (a, b) in w.iter().zip(&hz) {
        assert!((a / std::f64::consts::TAU - b).abs() <= 1e-15 * a);
    }
    // RP locked with d2 = 0.8 (all of link 2 out of the hub): 10 modes; at d2 = 0: none.
    let v: Value = serde_json::from_str(&run_ok(
        bin()
            .arg("modes")
            .arg(golden("crp.toml"))
            .args(["--q1", "-0.3", "--q2", "0.8"]),
    ))
    .unwrap();
    assert_eq!(v["omega"].as_array().unwrap().len(), 10);
}

#[test]
fn bad_input_gives_one_line_errors() {
    let cpr = golden("cpr.toml");
    let short = temp_text("short.json", "{\"q\":[0,0],\"qd\":[0,0]}");
    let e = run_err(bin().arg("matrices").arg(&cpr).arg("--state").arg(&short));
    assert!(e.contains("short.json") && e.contains("expected 14"), "{e}");
    let nan = temp_text("nan.json", &state_json(14, 0.5).replace("0.4", "1e999"));
    let e = run_err(bin().arg("matrices").arg(&cpr).arg("--state").arg(&nan));
    assert!(e.contains("nan.json"), "{e}");
    let out = temp_text("out.json", &state_json(14, 0.9));
    let e = run_err(
        bin()
            .arg("matrices")
            .arg(golden("crp.toml"))
            .arg("--state")
            .arg(&out),
    );
    assert!(e.contains("leave the hub"), "{e}");
    let e = run_err(bin().arg("check").arg("/nonexistent/scene.toml"));
    assert!(e.contains("/nonexistent/scene.toml"), "{e}");
    let bad = temp_text(
        "bad.toml",
        &std::fs::read_to_string(&cpr)
            .unwrap()
            .replace("length = 0.8", "length = -0.8"),
    );
    let e = run_err(bin().arg("check").arg(&bad));
    assert!(e.contains("bad.toml") && e.contains("link2.length"), "{e}");
    let e = run_err(bin().arg("rigid").arg(temp_text(
        "notraj.toml",
        "configuration = \"RR\"\n[link1]\nlength = 0.5\nmass = 1.0\n[link2]\nlength = 0.5\nmass_per_length = 1.0\nyoungs_modulus = 1e9\nsecond_moment = 1e-10\nelements = 0\n",
    )));
    assert!(e.contains("[trajectory]"), "{e}");
}

const SIM_HEADER: &str = "t,q1,q2,q1d,q2d,f1,f2,tip_x,tip_y,w_tip,slope_tip,energy";

/// `simulate` writes SPEC's columns on the grid; a forces CSV holds row i over (t_{i−1}, t_i].
/// Replaying a run's own forces from that CSV holds them: the force columns replay exactly,
/// and the tip differs from the run under the continuous expression by the hold's O(Δt)
/// bias — halving Δt halves it (a first-order convergence study; the integrator is second
/// order, so its own error is far smaller).
#[test]
fn simulate_columns_and_force_replay() {
    let mut bias = vec![];
    for steps in [50, 100] {
        let scene = temp_text(
            &format!("sim{steps}.toml"),
            &format!(
                "configuration = \"RR\"\n[link1]\nlength = 0.5\nmass = 0.5\n[link2]\nlength = 0.6\nmass_per_length = 0.3\nyoungs_modulus = 7e10\nsecond_moment = 1e-11\nelements = 4\n[drive]\nf1 = \"0.2*sin(2*t)\"\nf2 = \"-0.05*sin(3*t)\"\n[solver]\nduration = 0.5\nsteps = {steps}\nsubsteps = 4\n"
            ),
        );
        let out = temp_text(&format!("sim{steps}.csv"), "");
        run_ok(bin().arg("simulate").arg(&scene).arg("-o").arg(&out));
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), SIM_HEADER);
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), steps + 1);
        assert!(rows.iter().flatten().all(|x| x.is_finite()));
        assert!((rows[steps][0] - 0.5).abs() < 1e-15);
        let replay = temp_text(&format!("replay{steps}.csv"), "");
        run_ok(
            bin()
                .arg("simulate")
                .arg(&scene)
                .arg("--forces")
                .arg(&out)
                .arg("-o")
                .arg(&replay),
        );
        let again = std::fs::read_to_string(&replay).unwrap();
        let rows2: Vec<Vec<f64>> = again
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows2.len(), rows.len());
        for (a, b) in rows.iter().zip(&rows2) {
            assert_eq!(a[5..7], b[5..7], "force columns replay exactly");
        }
        let d = rows
            .iter()
            .zip(&rows2)
            .map(|(a, b)| (a[7] - b[7]).hypot(a[8] - b[8]))
            .fold(0.0, f64::max);
        bias.push(d);
    }
    let ratio = bias[0] / bias[1];
    assert!(
        bias[0] > 0.0 && (1.8..2.2).contains(&ratio),
        "hold bias {bias:?}"
    );
}

#[test]
fn simulate_bad_inputs_are_one_line_errors() {
    let scene = golden("cpr.toml");
    let bad = temp_text("bad_forces.csv", "t,f1\n0,1\n");
    let e = run_err(bin().arg("simulate").arg(&scene).arg("--forces").arg(&bad));
    assert!(e.contains("bad_forces.csv") && e.contains("f2"), "{e}");
    let bad = temp_text("nan_forces.csv", "t,f1,f2\n0,1,2\n0.1,x,2\n");
    let e = run_err(bin().arg("simulate").arg(&scene).arg("--forces").arg(&bad));
    assert!(e.contains("line 3") && e.contains("f1"), "{e}");
    // An RP run whose prescribed d2 leaves the hub stops with the time, rows written so far.
    let rp = temp_text(
        "out_of_link.toml",
        "configuration = \"RP\"\n[link1]\nlength = 0.2\nmass = 0.2\n[link2]\nlength = 0.8\nmass_per_length = 0.08\nyoungs_modulus = 2e10\nsecond_moment = 2e-13\nelements = 5\n[drive]\nq1 = \"0\"\nq2 = \"0.7 + 0.2*t\"\n[solver]\nduration = 1.0\nsteps = 100\n",
    );
    let out = temp_text("out_of_link.csv", "");
    let e = run_err(bin().arg("simulate").arg(&rp).arg("-o").arg(&out));
    assert!(e.contains("ran out of link at t = 0.5"), "{e}");
    let n = std::fs::read_to_string(&out).unwrap().lines().count();
    assert!((50..=52).contains(&n), "rows written up to the stop: {n}");
}

/// An output that cannot be written is a one-line error naming it, given before the command
/// runs (a horizon solve would otherwise end, after its run, in "cannot write"): a directory,
/// and a file in a directory that does not exist, for `inverse`, `simulate` and `rigid`.
#[test]
fn unwritable_outputs_fail_before_the_run() {
    let dir = common::temp_dir();
    let missing = dir.join("no/such/dir/out.csv");
    let scene = golden("cpr.toml");
    for target in [&dir, &missing] {
        let msgs = [
            run_err(
                bin()
                    .args(["inverse", "--solver", "horizon", "-o"])
                    .arg(target)
                    .arg(&scene),
            ),
            run_err(bin().args(["simulate", "-o"]).arg(target).arg(&scene)),
            run_err(bin().args(["rigid", "-o"]).arg(target).arg(&scene)),
        ];
        for msg in msgs {
            assert!(msg.contains(&target.display().to_string()), "{msg}");
            let why = if target == &dir {
                "it is a directory"
            } else {
                "no directory"
            };
            assert!(msg.contains(why), "{msg}");
        }
    }
}
