//! What the commands write (SPEC §4 "Inputs are never outputs", "Summaries", "Answers are
//! finite and sane, or an error"): an output that is an input is refused before the run by
//! path, symbolic link or hard link, and the input keeps its bytes; files are written whole;
//! the inverse summary is a struct printed one item a line or as one JSON object with SPEC's
//! keys, also when the run stops; a forces table must cover the run; an inverse answer
//! farther from the path than 10 % of the reach is refused.

use crate::common::{bin, golden, summary_json, temp_dir, temp_file, temp_text};
use flexlink::output::file::same_file;
use flexlink::output::summary::{InverseSummary, length, sig4};

/// C_PR shortened to `duration` s in `steps` steps, with `extra` lines in `[solver]`.
fn short_cpr(name: &str, duration: &str, steps: &str, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("duration = 4.0", &format!("duration = {duration}"))
        .replace("steps = 400", &format!("steps = {steps}"))
        .replace("[solver]", &format!("[solver]\n{extra}"));
    temp_text(name, &text)
}

/// Runs `args`, which must fail with one error line containing `want`; returns stderr.
fn refused(args: &[&std::ffi::OsStr], want: &str) -> String {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(!o.status.success(), "{args:?} should fail: {err}");
    let errors: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("flexlink: error"))
        .collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(errors[0].contains(want), "{want:?} not in {err}");
    err
}

#[test]
fn an_input_is_never_an_output() {
    let d = temp_dir();
    let scene = short_cpr("s.toml", "0.1", "10", "");
    let before = std::fs::read(&scene).unwrap();
    let link = d.join("link.toml");
    let hard = d.join("hard.toml");
    let _ = std::fs::remove_file(&link);
    let _ = std::fs::remove_file(&hard);
    std::os::unix::fs::symlink(&scene, &link).unwrap();
    std::fs::hard_link(&scene, &hard).unwrap();
    for out in [&scene, &link, &hard] {
        refused(
            &[
                "rigid".as_ref(),
                scene.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ],
            "is the same file as the input",
        );
    }
    // the scene given through the link, written to the scene itself
    refused(
        &[
            "rigid".as_ref(),
            link.as_os_str(),
            "-o".as_ref(),
            scene.as_os_str(),
        ],
        "is the same file as the input",
    );
    // a figure or plot onto the input
    refused(
        &[
            "sweep".as_ref(),
            scene.as_os_str(),
            "--plot".as_ref(),
            scene.as_os_str(),
        ],
        "is the same file as the input",
    );
    assert_eq!(
        std::fs::read(&scene).unwrap(),
        before,
        "the scene is unchanged"
    );
    // a forces table replayed onto itself
    let forces = d.join("f.csv");
    let o = bin()
        .arg("rigid")
        .arg(&scene)
        .arg("-o")
        .arg(&forces)
        .output()
        .unwrap();
    assert!(o.status.success());
    let table = std::fs::read(&forces).unwrap();
    refused(
        &[
            "simulate".as_ref(),
            scene.as_os_str(),
            "--forces".as_ref(),
            forces.as_os_str(),
            "-o".as_ref(),
            forces.as_os_str(),
        ],
        "is the same file as the input",
    );
    assert_eq!(std::fs::read(&forces).unwrap(), table);
    // merge names its output only by -o: shards alone are a usage error, not an overwrite
    let o = bin()
        .arg("merge")
        .arg(&forces)
        .arg(&forces)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    assert_eq!(std::fs::read(&forces).unwrap(), table);
}

#[test]
fn same_file_by_path_link_and_inode() {
    let d = temp_dir();
    let a = temp_text("a.txt", "a");
    let b = temp_text("b.txt", "a");
    assert!(same_file(&a, &a));
    assert!(same_file(
        &a,
        &d.join("../").join(d.file_name().unwrap()).join("a.txt")
    ));
    assert!(!same_file(&a, &b), "equal contents are not the same file");
    let new = d.join("new.csv");
    assert!(
        same_file(&new, &d.join(".").join("new.csv")),
        "paths of files not yet written"
    );
    assert!(!same_file(&new, &a));
}

#[test]
fn files_are_written_whole_and_a_stopped_run_keeps_its_rows() {
    // The paper's algorithm diverges on C_PR: the run stops, exits non-zero, and the CSV holds
    // the rows it reached, with no temporary sibling left beside it.
    let d = temp_dir();
    let out = d.join("cpr.csv");
    let o = bin()
        .args(["inverse", "--solver", "bisection", "--json"])
        .arg(golden("cpr.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
    for key in [
        "solver",
        "steps_written",
        "steps_total",
        "max_tip_error",
        "rms_tip_error",
        "failed_steps",
        "forward_integrations",
        "wall_s",
        "substeps",
        "self_check",
        "stopped",
    ] {
        assert!(summary.get(key).is_some(), "SPEC §4 key {key}: {summary}");
    }
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text.lines().count() as u64,
        summary["steps_written"].as_u64().unwrap() + 2,
        "header, row 0 and every step written"
    );
    let siblings: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(siblings.is_empty(), "{siblings:?}");
}

#[test]
fn a_forces_table_must_cover_the_run() {
    let scene = short_cpr("cover.toml", "0.1", "10", "");
    let part = temp_text("part.csv", "t,f1,f2\n0,0,0\n0.05,0.1,0.01\n");
    let err = refused(
        &[
            "simulate".as_ref(),
            scene.as_os_str(),
            "--forces".as_ref(),
            part.as_os_str(),
        ],
        "the forces cover t = 0 … 0.05 s, the run needs t = 0 … 0.1 s",
    );
    assert!(err.contains("part.csv"), "{err}");
    // a table from before t = 0 must start on the grid extended back (SPEC §4: the replay
    // then starts there); one off it is refused rather than silently shifted
    let early = temp_text("early.csv", "t,f1,f2\n-0.005,0,0\n0,0,0\n0.1,0,0\n");
    refused(
        &[
            "simulate".as_ref(),
            scene.as_os_str(),
            "--forces".as_ref(),
            early.as_os_str(),
        ],
        "the forces start at t = -0.005 s, which is not on the scene's grid",
    );
    let on_grid = temp_text("on_grid.csv", "t,f1,f2\n-0.02,0,0\n0,0,0\n0.1,0,0\n");
    let out = temp_dir().join("early_run.csv");
    let o = bin()
        .args(["simulate".as_ref(), scene.as_os_str(), "--forces".as_ref()])
        .arg(&on_grid)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let first: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[0].parse::<f64>().unwrap(), -0.02, "{text}");
    // 2 steps before 0 and the 10 of the scene, row 0 and the header
    assert_eq!(text.lines().count(), 14);
}

#[test]
fn an_inverse_answer_far_from_the_path_is_refused() {
    // C_PR at ω = 50 rad/s over 0.1 s: no bounded force makes the flexible tip follow a circle
    // of 0.3 m at 15 m/s; the horizon solver's best stays metres away (its tip error exceeds
    // the reach), and so does the stable inverse's in its windows, so the answer is refused,
    // with its rows written and its summary's reason.
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("omega = 1.0", "omega = 50.0")
        .replace("duration = 4.0", "duration = 0.1")
        .replace("steps = 400", "steps = 10")
        .replace(
            "[solver]",
            "[solver]\nhorizon_max_iterations = 2\nstable_max_iterations = 2",
        );
    let scene = temp_text("fast.toml", &text);
    for (solver, rows) in [("horizon", 12), ("stable", 0)] {
        let out = temp_dir().join(format!("fast_{solver}.csv"));
        let o = bin()
            .args(["inverse", "--json", "--solver", solver])
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(!o.status.success());
        let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
        let stopped = summary["stopped"].as_str().unwrap();
        assert!(stopped.contains("beyond 10 % of the reach"), "{stopped}");
        let lines = std::fs::read_to_string(&out).unwrap().lines().count();
        if rows > 0 {
            assert!(summary["max_tip_error"].as_f64().unwrap() > 0.1);
            assert_eq!(lines, rows);
        } else {
            // the rows on the grid extended to the windows, all written
            let total = summary["steps_total"].as_u64().unwrap() as usize;
            assert!(total > 10, "{summary}");
            assert_eq!(lines, total + 2);
        }
    }
}

#[test]
fn the_summary_prints_one_item_a_line_with_four_digits() {
    let s = InverseSummary {
        solver: "horizon",
        steps_written: 400,
        steps_total: 400,
        max_tip_error: 2.9604e-3,
        rms_tip_error: 1.0e-3,
        failed_steps: 0,
        forward_integrations: 12345,
        wall_s: 12.3456,
        substeps: 40,
        self_check: None,
        max_tip_error_refined: None,
        stopped: Some("why".into()),
        pre_actuation: 0.0,
        post_actuation: 0.0,
        zeros: None,
        max_delta: 1.0,
        force_units: ["N", "N·m"],
        max_force: [1.0, 2.0],
        max_force_rigid: [1.0, 2.0],
        max_force_difference: [0.0, 0.0],
        max_link2_rate: [3.0, 0.5],
        horizon: None,
        stable: None,
    };
    let text = s.to_string();
    assert!(text.lines().all(|l| l.contains(": ")), "{text}");
    assert!(text.contains("\nmax tip error: 2.96 mm\n"), "{text}");
    assert!(text.contains("\nwall time: 12.35 s"), "{text}");
    assert!(text.contains("\nstopped: why\n"), "{text}");
    assert!(text.contains("self-check (replay at twice the substeps): failed\n"));
    // 4 significant digits as the quantity reads best (issue 29): plain decimals with the
    // trailing zeros dropped, exponents outside [1e-3, 1e5), SI prefixes on lengths
    assert_eq!(sig4(0.0), "0");
    assert_eq!(sig4(2.350), "2.35");
    assert_eq!(sig4(19.006), "19.01");
    assert_eq!(sig4(99999.9), "1.000e5");
    assert_eq!(sig4(0.0086944), "0.008694");
    assert_eq!(sig4(-123456.0), "-1.235e5");
    assert_eq!(sig4(1.2344e-4), "1.234e-4");
    assert_eq!(length(9.8276e-6), "9.828 µm");
    assert_eq!(length(0.48362), "0.4836 m");
    assert_eq!(length(2.0e-10), "0.2 nm");
    assert_eq!(length(0.0), "0 m");
    let json: serde_json::Value = serde_json::to_value(&s).unwrap();
    assert_eq!(json["self_check"], serde_json::Value::Null);
    assert_eq!(json["stopped"], "why");
    assert!(json.get("horizon").is_none());
}

/// A `matrices` state file `name` for C_PR's 14 coordinates: the joints at `joints`, every
/// elastic coordinate at `elastic`, every rate at `rate`.
fn state_file(name: &str, joints: [f64; 2], elastic: f64, rate: f64) -> std::path::PathBuf {
    let mut q = vec![elastic; 14];
    (q[0], q[1]) = (joints[0], joints[1]);
    let text = serde_json::json!({"q": q, "qd": vec![rate; 14]}).to_string();
    temp_text(name, &text)
}

/// `/dev/full` opened for writing: every write fails with ENOSPC.
#[cfg(target_os = "linux")]
fn dev_full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

/// `args` with stdout onto `/dev/full` and, separately, onto a pipe closed before it is
/// written: a full stdout is one error line and exit 1, a closed one ends quietly with exit 0;
/// neither panics (exit 101).
#[cfg(target_os = "linux")]
fn stdout_full_and_closed(args: &[&std::ffi::OsStr]) {
    let full = dev_full();
    let o = bin().args(args).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?} onto /dev/full: {err}");
    let errors: Vec<&str> = err.lines().filter(|l| !l.contains(": warning: ")).collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(errors[0].contains("cannot write to stdout"), "{err}");
    let mut child = bin()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?} onto a closed pipe: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_or_closed_stdout_is_an_error_line_or_a_quiet_end_never_a_panic() {
    let cpr = golden("cpr.toml");
    let state = state_file("state.json", [0.1, 0.2], 0.0, 0.1);
    let rigid = golden("rr.toml");
    let suite = temp_dir().join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::copy(&rigid, suite.join("rr.toml")).unwrap();
    let short = short_cpr("short.toml", "0.1", "10", "");
    let csv = temp_file("out.csv");
    let cases: Vec<Vec<&std::ffi::OsStr>> = vec![
        vec!["check".as_ref(), cpr.as_os_str()],
        vec!["check".as_ref(), "--json".as_ref(), cpr.as_os_str()],
        vec![
            "matrices".as_ref(),
            cpr.as_os_str(),
            "--state".as_ref(),
            state.as_os_str(),
        ],
        vec!["paper-check".as_ref()],
        vec!["suite".as_ref(), suite.as_os_str()],
        vec!["rigid".as_ref(), cpr.as_os_str()],
        vec![
            "inverse".as_ref(),
            short.as_os_str(),
            "-o".as_ref(),
            csv.as_os_str(),
        ],
    ];
    for args in &cases {
        stdout_full_and_closed(args);
    }
}

#[cfg(target_os = "linux")]
#[test]
fn an_error_with_a_full_stderr_exits_1_without_a_panic() {
    let full = dev_full();
    let missing = temp_file("missing.toml");
    let o = bin()
        .arg("check")
        .arg(&missing)
        .stderr(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

/// A write that the file-size limit stops (`ulimit -f`, standing in for a full disk) is one
/// error line naming the file; the file keeps its old bytes and no temporary is left, however
/// often it is retried.
#[cfg(target_os = "linux")]
#[test]
fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
    let dir = temp_dir().join("limited");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.csv");
    std::fs::write(&out, "old\n").unwrap();
    let cmd = format!(
        "ulimit -f 20 && exec '{}' rigid '{}' -o '{}'",
        env!("CARGO_BIN_EXE_flexlink"),
        golden("cpr.toml").display(),
        out.display()
    );
    for _ in 0..2 {
        let o = std::process::Command::new("sh")
            .args(["-c", &cmd])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("out.csv"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old\n");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.csv")]);
}

/// Messages say the true values once: a window's bound in seconds, d2 at full precision, and
/// an error that embeds its cause not repeated.
#[test]
fn messages_state_values_in_their_units_and_once() {
    let long = short_cpr("long.toml", "4.0", "400", "pre_actuation = 1e6");
    refused(
        &["inverse".as_ref(), long.as_os_str()],
        "at most 10000000 grid steps of 0.01 s, i.e. 100000 s (got 1000000)",
    );
    let state = state_file("d2.json", [0.1, 0.80000001], 0.0, 0.0);
    let crp = golden("crp.toml");
    refused(
        &[
            "matrices".as_ref(),
            crp.as_os_str(),
            "--state".as_ref(),
            state.as_os_str(),
        ],
        "d2 = 0.80000001 m exceeds L2 = 0.8 m",
    );
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("center = [0.5, 0.0]", "center = [5.0, 0.0]");
    let far = temp_text("far.toml", &text);
    for command in ["rigid", "simulate"] {
        let err = refused(
            &[command.as_ref(), far.as_os_str()],
            "outside the workspace",
        );
        assert_eq!(err.matches("outside the workspace").count(), 1, "{err}");
    }
}

/// `flexlink inverse SCENE --json -o FILE`: its exit code, stderr and the JSON summary.
fn inverse_json(scene: &std::path::Path) -> (Option<i32>, String, serde_json::Value) {
    let o = bin()
        .arg("inverse")
        .arg(scene)
        .arg("--json")
        .arg("-o")
        .arg(scene.with_extension("csv"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let json = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {err}"));
    (o.status.code(), err, json)
}

/// C_PR with `[solver]` lines `extra` (the full 4 s, 400 steps).
fn cpr_with(name: &str, extra: &str) -> std::path::PathBuf {
    short_cpr(name, "4.0", "400", extra)
}

/// An answer is judged by its own refined replay on [0, T] (SPEC §4): C_PR's stable inverse
/// without windows tracks within 11 mm in its own run, but the same forces at twice the
/// substeps miss the path by 0.23 m (23 % of the reach; 0.22 m at four times, measured in
/// issue 29): refused, exit 1, the refined figure in the summary.
#[test]
#[ignore = "about 4 s in release; tools/test.sh stage 2"]
fn an_answer_its_refined_replay_contradicts_is_refused() {
    let scene = cpr_with("nowin.toml", "pre_actuation = 0.0\npost_actuation = 0.0");
    let (code, err, json) = inverse_json(&scene);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("replayed with twice the substeps"), "{err}");
    let own = json["max_tip_error"].as_f64().unwrap();
    let refined = json["max_tip_error_refined"].as_f64().unwrap();
    assert!(own < 0.1 && refined > 0.1, "{json}");
}

/// The tip before 0 is free by design (the stable inverse's pre-window): C_PR with one
/// element tracks the path on [0, T] within 17 µm, refined replay included, though its tip is
/// 0.12 m off at t = −2.21 s (issue 29); the answer stands, exit 0.
#[test]
#[ignore = "about 14 s in release; tools/test.sh stage 2"]
fn a_good_answer_is_not_refused_for_its_windows() {
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("elements = 5", "elements = 1");
    let scene = temp_text("one.toml", &text);
    let (code, err, json) = inverse_json(&scene);
    assert_eq!(code, Some(0), "{err}");
    let reach = 1.0;
    assert!(
        json["max_tip_error"].as_f64().unwrap() < 1e-4 * reach,
        "{json}"
    );
    assert!(
        json["max_tip_error_refined"].as_f64().unwrap() < 1e-4 * reach,
        "{json}"
    );
    assert!(json.get("stopped").is_none(), "{json}");
}

/// A special file is written through, never replaced (SPEC §4): C_PR's rigid rows onto a
/// FIFO reach its reader whole and the FIFO stays one; `/dev/null` stays a device.
#[cfg(target_os = "linux")]
#[test]
fn a_special_file_is_written_through_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let cpr = golden("cpr.toml");
    let expected = bin().arg("rigid").arg(&cpr).output().unwrap().stdout;
    let fifo = temp_file("rows.fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = bin()
        .arg("rigid")
        .arg(&cpr)
        .arg("-o")
        .arg(&fifo)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(reader.join().unwrap(), expected);
    let kind = std::fs::metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo());
    let o = bin()
        .args([
            "rigid".as_ref(),
            cpr.as_os_str(),
            "-o".as_ref(),
            "/dev/null".as_ref(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let kind = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(kind.is_char_device());
}

/// Outputs that cannot be written are refused before the run: no output is written, and the
/// error names the path — a name ending in `/`, `--plots` onto an existing regular file, a
/// directory the user cannot write into (checked where the test's user cannot, i.e. not
/// as root).
#[test]
fn a_trailing_slash_plots_onto_a_file_and_a_locked_directory_are_refused_before_the_run() {
    let scene = short_cpr("s.toml", "0.1", "10", "");
    let csv = temp_file("rows.csv");
    let slash = format!("{}/", temp_file("rows2.csv").display());
    refused(
        &[
            "inverse".as_ref(),
            scene.as_os_str(),
            "-o".as_ref(),
            slash.as_ref(),
        ],
        "cannot end in a path separator",
    );
    let file = temp_text("plain.txt", "a file\n");
    refused(
        &[
            "inverse".as_ref(),
            scene.as_os_str(),
            "-o".as_ref(),
            csv.as_os_str(),
            "--plots".as_ref(),
            file.as_os_str(),
        ],
        "no directory",
    );
    assert!(!csv.exists());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "a file\n");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let locked = temp_dir().join("locked");
        std::fs::create_dir_all(&locked).unwrap();
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        let blocked = std::fs::File::create(locked.join("probe")).is_err();
        if blocked {
            let out = locked.join("rows.csv");
            refused(
                &[
                    "inverse".as_ref(),
                    scene.as_os_str(),
                    "-o".as_ref(),
                    out.as_os_str(),
                ],
                "cannot create a file in",
            );
        }
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

/// Products of valid inputs are checked as well as the inputs (issue 29): where they
/// overflow or leave double precision, the command is one error line naming the file or key,
/// never a JSON `null` with exit 0.
#[test]
fn results_that_overflow_are_errors_not_nulls() {
    let cpr = golden("cpr.toml");
    let fast = state_file("fast.json", [0.1, 0.2], 0.0, 1e300);
    let err = refused(
        &[
            "matrices".as_ref(),
            cpr.as_os_str(),
            "--state".as_ref(),
            fast.as_os_str(),
        ],
        "Coriolis vector is not finite",
    );
    assert!(err.contains("fast.json"), "{err}");
    let far = state_file("far.json", [0.1, 0.2], 1e160, 0.0);
    refused(
        &[
            "matrices".as_ref(),
            cpr.as_os_str(),
            "--state".as_ref(),
            far.as_os_str(),
        ],
        "is not finite",
    );
    let text = std::fs::read_to_string(&cpr).unwrap();
    let huge = text
        .replace("youngs_modulus = 2e10", "youngs_modulus = 1e300")
        .replace("second_moment = 2e-13", "second_moment = 1e10");
    let huge = temp_text("huge.toml", &huge);
    for command in ["check", "simulate", "modes"] {
        refused(
            &[command.as_ref(), huge.as_os_str()],
            "link2.youngs_modulus",
        );
    }
    let light = temp_text(
        "light.toml",
        &text.replace("mass_per_length = 0.0785", "mass_per_length = 1e-20"),
    );
    refused(
        &["modes".as_ref(), light.as_os_str()],
        "not resolved in double precision",
    );
}

/// A stable solve that does not converge says so on stderr with its cause and what to try
/// (issue 29): undamped C_PR has zeros on the imaginary axis (|Re| at rounding), which its
/// windows cannot pin; it stalls about 2 mm from the path (docs/stable.md).
#[test]
#[ignore = "about 10 s in release; tools/test.sh stage 2"]
fn an_unconverged_stable_solve_warns_with_its_cause() {
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("alpha = 0.005", "alpha = 0.0")
        .replace("beta = 0.007", "beta = 0.0");
    let scene = temp_text("undamped.toml", &text);
    let (_, err, json) = inverse_json(&scene);
    assert_eq!(json["stable"]["stop"], "stalled", "{json}");
    let warning = err
        .lines()
        .find(|l| l.contains("the stable inverse stopped stalled"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(warning.contains("near the imaginary axis"), "{warning}");
    assert!(warning.contains("try damping"), "{warning}");
}

/// A stray row does not stretch a run (issue 29): beyond [0, T] a forces table extends the
/// run row by row, as an inverse's windows do; a row farther from its neighbour there than
/// the scene's duration is an error naming it, before any step.
#[test]
fn a_stray_force_row_is_an_error_naming_it() {
    let scene = short_cpr("s.toml", "0.1", "10", "");
    let grid: Vec<String> = (-5..=15)
        .map(|k| format!("{},0.0,0.0", k as f64 * 0.01))
        .collect();
    let table = |first: Option<&str>, last: Option<&str>| {
        let mut lines = vec!["t,f1,f2"];
        lines.extend(first);
        lines.extend(grid.iter().map(String::as_str));
        lines.extend(last);
        lines.join("\n") + "\n"
    };
    let ok = temp_text("ok.csv", &table(None, None));
    let o = bin()
        .args([
            "simulate".as_ref(),
            scene.as_os_str(),
            "--forces".as_ref(),
            ok.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (name, first, last, row) in [
        ("late.csv", None, Some("1e6,0,0"), "row 22 (t = 1e6 s)"),
        ("huge.csv", None, Some("1e300,0,0"), "row 22 (t = 1e300 s)"),
        ("early.csv", Some("-1e3,0,0"), None, "row 1 (t = -1000 s)"),
    ] {
        let f = temp_text(name, &table(first, last));
        refused(
            &[
                "simulate".as_ref(),
                scene.as_os_str(),
                "--forces".as_ref(),
                f.as_os_str(),
            ],
            row,
        );
    }
}

/// A long run shows progress where stderr is not a terminal (issue 29): C_PR's stable inverse
/// (about 7 s) writes an occasional `flexlink: progress:` line, the first after 2 s.
#[test]
#[ignore = "about 7 s in release; tools/test.sh stage 2"]
fn a_long_run_shows_progress_off_a_terminal() {
    let (code, err, _) = inverse_json(&cpr_with("progress.toml", ""));
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("flexlink: progress: "))
        .collect();
    assert!(!lines.is_empty(), "{err}");
    assert!(lines.iter().all(|l| l.contains(" iterations")), "{err}");
}
