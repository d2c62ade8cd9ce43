//! `flexlink sweep` and `flexlink merge` (SPEC §4, issue 7): the columns, finite rows, a
//! deterministic shard partition whose merge equals the unsharded sweep, one-line errors.
//! On a 0.05 s cut of C_PR so that the whole sweep takes a few seconds.

mod common;

use common::{bin, golden, temp_dir};
use flexlink::sweep::{COLUMNS, default_plan};
use std::path::PathBuf;

/// SPEC §4's columns, in order, first.
const SPEC: &str = "method,steps,epsilon,elements,wall_s,max_tip_error,rms_tip_error,max_delta,forward_steps,failed_steps";

/// C_PR over its first 0.05 s (5 steps of 10 ms).
fn short_cpr() -> PathBuf {
    let text = std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("duration = 4.0", "duration = 0.05")
        .replace("steps = 400", "steps = 5");
    let p = temp_dir().join("cpr_short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn flexlink(args: &[&std::ffi::OsStr]) -> std::process::Output {
    bin().args(args).output().unwrap()
}

/// The CSV without the wall_s column (the only one that differs between runs).
fn without_wall(csv: &str) -> Vec<String> {
    let k = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "wall_s")
        .unwrap();
    csv.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn sweep_shards_merge_and_plot() {
    let scene = short_cpr();
    let d = temp_dir();
    let (full, s1, s2, merged, svg) = (
        d.join("full.csv"),
        d.join("s1.csv"),
        d.join("s2.csv"),
        d.join("merged.csv"),
        d.join("sweep.svg"),
    );
    let ok = |o: std::process::Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    ok(flexlink(&[
        "sweep".as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        full.as_os_str(),
        "--plot".as_ref(),
        svg.as_os_str(),
    ]));
    for (k, f) in [("1/2", &s1), ("2/2", &s2)] {
        ok(flexlink(&[
            "sweep".as_ref(),
            scene.as_os_str(),
            "-o".as_ref(),
            f.as_os_str(),
            "--shard".as_ref(),
            k.as_ref(),
        ]));
    }
    ok(flexlink(&[
        "merge".as_ref(),
        "-o".as_ref(),
        merged.as_os_str(),
        s2.as_os_str(),
        s1.as_os_str(),
    ]));
    let full_text = std::fs::read_to_string(&full).unwrap();
    assert!(full_text.starts_with(SPEC));
    assert_eq!(full_text.lines().next().unwrap(), COLUMNS.join(","));
    assert!(!full_text.to_lowercase().contains("nan"));
    let plan = default_plan(&flexlink::scene::Scene::from_file(&scene).unwrap()).unwrap();
    assert_eq!(full_text.lines().count(), plan.len() + 1);
    // Every method of the list appears; every numeric cell is finite.
    for m in ["bisection", "horizon", "generalized-alpha", "dopri5"] {
        assert!(
            full_text.lines().any(|l| l.starts_with(&format!("{m},"))),
            "{m}"
        );
    }
    for l in full_text.lines().skip(1) {
        for c in l.split(',') {
            if let Ok(x) = c.parse::<f64>() {
                assert!(x.is_finite(), "{l}");
            }
        }
    }
    // Shards partition the list; merged (in any input order) equals the unsharded sweep.
    let n1 = std::fs::read_to_string(&s1).unwrap().lines().count() - 1;
    let n2 = std::fs::read_to_string(&s2).unwrap().lines().count() - 1;
    assert_eq!(n1 + n2, plan.len());
    let merged_text = std::fs::read_to_string(&merged).unwrap();
    assert_eq!(without_wall(&merged_text), without_wall(&full_text));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") && svg_text.contains("dopri5"));
}

#[test]
fn merge_refuses_a_mismatched_header_naming_the_file() {
    let d = temp_dir();
    let a = d.join("a.csv");
    let b = d.join("b.csv");
    std::fs::write(&a, format!("{}\n", COLUMNS.join(","))).unwrap();
    std::fs::write(&b, "method,steps\nx,1\n").unwrap();
    let out = flexlink(&[
        "merge".as_ref(),
        "-o".as_ref(),
        d.join("m.csv").as_os_str(),
        a.as_os_str(),
        b.as_os_str(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("b.csv") && err.contains("header differs"),
        "{err}"
    );
}

#[test]
fn bad_shard_and_missing_sections_are_one_line_errors() {
    let scene = short_cpr();
    for bad in ["0/2", "3/2", "x", "1/0"] {
        let out = flexlink(&[
            "sweep".as_ref(),
            scene.as_os_str(),
            "--shard".as_ref(),
            bad.as_ref(),
        ]);
        assert!(!out.status.success());
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains("--shard"), "{err}");
    }
    let p = temp_dir().join("nosolver.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&p, &text[..text.find("[solver]").unwrap()]).unwrap();
    let out = flexlink(&["sweep".as_ref(), p.as_os_str()]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("nosolver.toml") && err.contains("[solver]"),
        "{err}"
    );
}
