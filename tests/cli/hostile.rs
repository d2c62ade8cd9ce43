//! Hostile inputs to the binary (SPEC §4 "Answers are finite and sane, or an error"): scenes
//! and force tables mutated at random must end, within a bounded time, either in exit 0 with
//! finite output whose inverse tip stays within 10 % of the reach of the path, or in a
//! non-zero exit with exactly one error line — never a panic, never NaN or infinity in a CSV.

use crate::common::{bin, golden, temp_dir};
use proptest::prelude::*;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// A run of the short scenes below takes well under a second; 60 s is the bound of a hang
/// (the whole test would otherwise wait forever), generous for a loaded 2-core machine.
const RUN_LIMIT: Duration = Duration::from_secs(60);

/// The paper's C_PR, shortened to 0.1 s in 10 steps so that every run is cheap.
fn base_scene() -> String {
    std::fs::read_to_string(golden("cpr.toml"))
        .unwrap()
        .replace("duration = 4.0", "duration = 0.1")
        .replace("steps = 400", "steps = 10")
}

/// Runs the binary with `args`, killing it after [`RUN_LIMIT`]: (success, stderr).
fn run(args: &[&std::ffi::OsStr]) -> (bool, String) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.success(), err);
        }
        if start.elapsed() > RUN_LIMIT {
            child.kill().unwrap();
            panic!("flexlink {args:?} ran longer than {RUN_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The reach L1 + L2 \[m\] of a scene's text (only read for a run that succeeded, whose scene
/// therefore has both lengths).
fn reach(scene: &str) -> f64 {
    let t: toml::Table = scene.parse().unwrap();
    ["link1", "link2"]
        .iter()
        .map(|l| {
            t[*l]["length"]
                .as_float()
                .or(t[*l]["length"].as_integer().map(|i| i as f64))
        })
        .map(|x| x.unwrap())
        .sum()
}

/// The outcome's contract: no panic; a failure is one error line; a success wrote a CSV
/// without NaN or infinity; an inverse success stays within 10 % of the `reach` L1 + L2 \[m\].
fn assert_contract(what: &str, ok: bool, err: &str, csv: &Path, reach: f64) {
    assert!(!err.contains("panicked"), "{what}: {err}");
    let errors: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("flexlink: error"))
        .collect();
    if !ok {
        assert_eq!(errors.len(), 1, "{what}: one error line: {err}");
        assert!(errors[0].len() < 600, "{what}: a short line: {}", errors[0]);
        return;
    }
    let text = std::fs::read_to_string(csv).unwrap();
    for word in ["NaN", "inf"] {
        assert!(!text.contains(word), "{what}: {word} in the output");
    }
    if let Some(k) = text
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c == "tip_error"))
    {
        for line in text.lines().skip(1) {
            let e: f64 = line.split(',').nth(k).unwrap().parse().unwrap();
            assert!(
                e <= 0.1 * reach,
                "{what}: tip error {e} m accepted (reach {reach} m)"
            );
        }
    }
}

/// A value for a key: physical, degenerate or absurd.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e300".to_string()),
        Just("1e-300".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("\"text\"".to_string()),
        (0.0f64..5.0).prop_map(|x| format!("{x}")),
        (1u32..2000).prop_map(|k| k.to_string()),
    ]
}

/// An expression in t: smooth, singular at a grid time, or undefined somewhere.
fn expression() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1/(t-0.05)".to_string()),
        Just("sqrt(t)".to_string()),
        Just("ln(t)".to_string()),
        Just("t^2.5".to_string()),
        Just("tan(pi/2 + 0*t)".to_string()),
        Just("exp(1000*t)".to_string()),
        Just("sqrt(-1 - t)".to_string()),
        Just("0.1*sin(3*t)".to_string()),
        Just("1/0".to_string()),
    ]
}

/// The keys of the base scene that the mutations change.
const KEYS: [&str; 11] = [
    "length = 0.2",
    "mass = 0.157",
    "length = 0.8",
    "mass_per_length = 0.0785",
    "youngs_modulus = 2e10",
    "second_moment = 2e-13",
    "elements = 5",
    "radius = 0.3",
    "omega = 1.0",
    "duration = 0.1",
    "steps = 10",
];

/// A mutation of the base scene.
fn scene() -> impl Strategy<Value = String> {
    let keys = prop::sample::select(KEYS.to_vec());
    prop_oneof![
        (keys, value()).prop_map(|(k, v)| {
            let name = k.split(" = ").next().unwrap();
            base_scene().replacen(k, &format!("{name} = {v}"), 1)
        }),
        (expression(), expression()).prop_map(|(x, y)| {
            let s = base_scene();
            let a = s.find("[trajectory]").unwrap();
            let b = s[a..].find("\n[").map_or(s.len(), |k| a + k);
            format!(
                "{}[trajectory]\nkind = \"expr\"\nx = \"0.5 + 0.1*{x}\"\ny = \"0.1*{y}\"\n{}",
                &s[..a],
                &s[b..]
            )
        }),
        (expression(), expression()).prop_map(|(f1, f2)| format!(
            "{}\n[drive]\nf1 = \"{f1}\"\nf2 = \"{f2}\"\n",
            base_scene()
        )),
    ]
}

/// A forces table for `simulate --forces`: rows at grid times with a mutation.
fn forces() -> impl Strategy<Value = String> {
    let cell = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("".to_string()),
        Just("x".to_string()),
        (-10.0f64..10.0).prop_map(|x| format!("{x}")),
    ];
    (0usize..12, 0usize..3, cell, prop::bool::ANY, 1usize..12).prop_map(
        |(row, colm, cell, header_ok, rows)| {
            let mut text = String::from(if header_ok { "t,f1,f2\n" } else { "t,f1\n" });
            for i in 0..rows {
                let mut cells: [String; 3] =
                    [format!("{}", i as f64 * 0.01), "0.1".into(), "0.01".into()];
                if i == row {
                    cells[colm] = cell.clone();
                }
                text.push_str(&cells.join(","));
                text.push('\n');
            }
            text
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(17),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_scenes_end_in_an_error_or_a_sane_answer(text in scene()) {
        let d = temp_dir();
        let id = format!("{:016x}", {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            text.hash(&mut h);
            h.finish()
        });
        let scene = d.join(format!("{id}.toml"));
        std::fs::write(&scene, &text).unwrap();
        for cmd in [&["rigid"][..], &["simulate"], &["inverse", "--solver", "bisection"]] {
            let csv = d.join(format!("{id}-{}.csv", cmd[0]));
            let mut args: Vec<&std::ffi::OsStr> = cmd.iter().map(|a| a.as_ref()).collect();
            args.push(scene.as_os_str());
            args.push("-o".as_ref());
            args.push(csv.as_os_str());
            let (ok, err) = run(&args);
            let r = if ok { reach(&text) } else { 0.0 };
            assert_contract(&format!("{cmd:?} on\n{text}"), ok, &err, &csv, r);
        }
    }

    #[test]
    fn mutated_force_tables_end_in_an_error_or_a_finite_run(table in forces()) {
        let d = temp_dir();
        let scene = d.join("forces-base.toml");
        std::fs::write(&scene, base_scene()).unwrap();
        let forces = d.join(format!("forces-{}.csv", table.len()));
        std::fs::write(&forces, &table).unwrap();
        let csv = d.join("forces-out.csv");
        let (ok, err) = run(&[
            "simulate".as_ref(),
            scene.as_os_str(),
            "--forces".as_ref(),
            forces.as_os_str(),
            "-o".as_ref(),
            csv.as_os_str(),
        ]);
        assert_contract(&format!("simulate --forces\n{table}"), ok, &err, &csv, 1.0);
    }
}

/// The stable inverse (`flexlink inverse`'s default, whose runs cost seconds, so not in the
/// property test above): every key of the base scene set to each hostile value in turn ends
/// in one error line or a finite, sane answer, in bounded time.
#[test]
#[ignore = "about 20 s; tools/test.sh stage 2"]
fn the_stable_inverse_on_every_hostile_key_ends_in_an_error_or_a_sane_answer() {
    let d = temp_dir();
    for k in KEYS {
        for v in ["0", "-1", "1e300", "nan", "inf", "\"x\"", "1e-9", "3"] {
            let name = k.split(" = ").next().unwrap();
            let text = base_scene().replacen(k, &format!("{name} = {v}"), 1);
            let scene = d.join("stable-hostile.toml");
            std::fs::write(&scene, &text).unwrap();
            let csv = d.join("stable-hostile.csv");
            let _ = std::fs::remove_file(&csv);
            let (ok, err) = run(&[
                "inverse".as_ref(),
                scene.as_os_str(),
                "-o".as_ref(),
                csv.as_os_str(),
            ]);
            let r = if ok { reach(&text) } else { 0.0 };
            assert_contract(
                &format!("stable inverse with {name} = {v}"),
                ok,
                &err,
                &csv,
                r,
            );
        }
    }
}
