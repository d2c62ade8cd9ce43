//! Shared helpers of the integration tests: model strategies, tolerances, the binary, the
//! golden scenes, per-test scratch files and the CSV and JSON readers.
#![allow(dead_code)]

use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::robot::{Configuration, JointKind};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// Relative tolerance for two computations of the same exact quantity in f64 that differ only
/// in the order of their operations (sums of O(100) terms): 1e4 ulps.
pub const ROUNDING: f64 = 1e4 * f64::EPSILON;

pub const CONFIGS: [Configuration; 4] = [
    Configuration::RR,
    Configuration::RP,
    Configuration::PR,
    Configuration::PP,
];

/// A random robot and a random admissible state (q, q̇).
#[derive(Clone, Debug)]
pub struct Case {
    pub model: Model,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

pub fn model_strategy() -> impl Strategy<Value = Model> {
    (
        0usize..4,
        0.1f64..2.0,
        0.2f64..3.0,
        -3.0f64..3.0,
        -3.0f64..3.0,
        0usize..7,
        (0.01f64..2.0, 0.01f64..2.0, 1.0f64..1e4),
        prop::option::of(0.0f64..1.0),
        prop::option::of((0.0f64..0.1, 0.0f64..0.01, any::<bool>())),
        prop::bool::weighted(0.3),
        prop::bool::weighted(0.5),
    )
        .prop_map(
            |(c, l1, l2, a0, b0, n, (m1, m2, ei), mt, damp, stiff, aligned)| {
                let configuration = CONFIGS[c];
                let geometry = Geometry {
                    configuration,
                    l1,
                    l2,
                    alpha0: if configuration.joint1() == JointKind::Prismatic {
                        a0
                    } else {
                        0.0
                    },
                    beta0: if configuration.joint2() == JointKind::Prismatic {
                        b0
                    } else {
                        0.0
                    },
                };
                let m = Model::new(
                    geometry,
                    n,
                    m1,
                    m2,
                    ei,
                    mt,
                    damp.map(|(alpha, beta, joints)| Rayleigh {
                        alpha,
                        beta,
                        joints,
                    }),
                    None,
                );
                // Geometric stiffening (R joint 2 only) on some of the robots, the hub-aligned link 2
                // on half of those with a P joint 2.
                if stiff && n > 0 && configuration.joint2() == JointKind::Revolute {
                    m.with_geometric_stiffening()
                } else if aligned {
                    m.with_hub_aligned()
                } else {
                    m
                }
            },
        )
}

pub fn case_strategy() -> impl Strategy<Value = Case> {
    model_strategy().prop_flat_map(|model| {
        let dofs = model.dofs();
        let l2 = model.geometry.l2;
        let q2 = if model.configuration().joint2() == JointKind::Prismatic {
            (0.0..=l2).boxed()
        } else {
            (-3.2f64..3.2).boxed()
        };
        (
            Just(model),
            -2.0f64..2.0,
            q2,
            prop::collection::vec(-0.1f64..0.1, dofs - 2),
            prop::collection::vec(-2.0f64..2.0, dofs),
        )
            .prop_map(|(model, q1, q2, u, qd)| {
                let mut q = vec![q1, q2];
                q.extend(u.iter().map(|x| x * model.geometry.l2));
                Case { model, q, qd }
            })
    })
}

/// max |a − b| over entries, relative to max(|b|, floor).
pub fn rel_err(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let scale = b.iter().fold(floor, |s, x| s.max(x.abs()));
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    if d.is_nan() {
        f64::INFINITY
    } else if d == 0.0 {
        0.0
    } else {
        d / scale
    }
}

/// Proptest settings: `PROPTEST_CASES` cases (default 64), no regression files.
pub fn proptest_config() -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        // (filters such as "n > 0, no stiffening" reject a third of the cases: room for a
        // large PROPTEST_CASES)
        max_global_rejects: 1 << 20,
        ..proptest::test_runner::Config::default()
    }
}

/// Rigid 2-DOF M and C·q̇ of each configuration, derived by hand (link 2 a uniform rod of mass
/// mb = m2·L2, a point mass mt at its tip, link 1 a uniform rod).
pub fn rigid_by_hand(model: &Model, q: [f64; 2], qd: [f64; 2]) -> (DMatrix<f64>, Vec<f64>) {
    let g = &model.geometry;
    let (l1, l2, m1, m2) = (g.l1, g.l2, model.m1, model.m2);
    let mb = m2 * l2;
    let mt = model.payload.unwrap_or(0.0);
    match g.configuration {
        Configuration::RR => {
            let (c2, s2) = (q[1].cos(), q[1].sin());
            let m11 = m1 * l1 * l1 / 3.0
                + mb * (l1 * l1 + l2 * l2 / 3.0 + l1 * l2 * c2)
                + mt * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2);
            let m12 = mb * (l2 * l2 / 3.0 + l1 * l2 * c2 / 2.0) + mt * (l2 * l2 + l1 * l2 * c2);
            let m22 = mb * l2 * l2 / 3.0 + mt * l2 * l2;
            let h = l1 * l2 * s2 * (mb / 2.0 + mt);
            (
                DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]),
                vec![
                    -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
                    h * qd[0] * qd[0],
                ],
            )
        }
        Configuration::PR => {
            let phi = g.alpha0 + q[1];
            let s = mb * l2 / 2.0 + mt * l2;
            let m11 = m1 + mb + mt;
            let m12 = s * phi.cos();
            let m22 = mb * l2 * l2 / 3.0 + mt * l2 * l2;
            (
                DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]),
                vec![-s * phi.sin() * qd[1] * qd[1], 0.0],
            )
        }
        Configuration::RP => {
            let (d2, cb, sb) = (q[1], g.beta0.cos(), g.beta0.sin());
            let a1 = l2 * (d2 - l2 / 2.0);
            let a2 = (d2.powi(3) - (d2 - l2).powi(3)) / 3.0;
            let m11 = m1 * l1 * l1 / 3.0
                + m2 * (l1 * l1 * l2 + a2 + 2.0 * l1 * cb * a1)
                + mt * (l1 * l1 + d2 * d2 + 2.0 * l1 * cb * d2);
            let m12 = (mb + mt) * l1 * sb;
            let m22 = mb + mt;
            let p = m2 * (d2 * d2 - (d2 - l2).powi(2) + 2.0 * l1 * cb * l2)
                + mt * (2.0 * d2 + 2.0 * l1 * cb);
            (
                DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]),
                vec![p * qd[0] * qd[1], -0.5 * p * qd[0] * qd[0]],
            )
        }
        Configuration::PP => {
            let phi = g.alpha0 + g.beta0;
            let m11 = m1 + mb + mt;
            let m12 = (mb + mt) * phi.sin();
            (
                DMatrix::from_row_slice(2, 2, &[m11, m12, m12, mb + mt]),
                vec![0.0, 0.0],
            )
        }
    }
}

/// The `flexlink` binary that `cargo test` built for these tests.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// A scene of `golden/scenes/` (`name` may name a subfolder: `extreme/d2_push.toml`).
pub fn golden(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("golden/scenes")
        .join(name)
}

/// The calling test's own scratch directory, created on first use:
/// `flexlink-tests-<pid>/<test name>` in the system's temporary directory. The process id
/// separates the test binaries (and reruns) and the test name separates the tests of one
/// binary, which libtest runs in parallel on threads named after them; a test on an unnamed
/// thread gets `main`.
pub fn temp_dir() -> std::path::PathBuf {
    let test: String = std::thread::current()
        .name()
        .unwrap_or("main")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    let dir = std::env::temp_dir()
        .join(format!("flexlink-tests-{}", std::process::id()))
        .join(test);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The path `name` in the calling test's [`temp_dir`] (not created).
pub fn temp_file(name: &str) -> std::path::PathBuf {
    temp_dir().join(name)
}

/// The file `name` in the calling test's [`temp_dir`], written with `text`.
pub fn temp_text(name: &str, text: &str) -> std::path::PathBuf {
    let p = temp_file(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A numeric CSV (read with the `csv` crate): its header and rows.
pub fn read_csv(p: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The index of column `name` in a CSV header.
pub fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("column {name}"))
}

/// The inverse summary printed by `--json` (the last line of `stdout` that is a JSON object).
pub fn summary_json(stdout: &str) -> serde_json::Value {
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("no JSON summary: {stdout}"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

/// The number at the JSON pointer `key` (e.g. `/max_tip_error`, `/horizon/cost/1`) of a
/// summary.
pub fn summary_figure(summary: &serde_json::Value, key: &str) -> f64 {
    summary
        .pointer(key)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("{key} missing or not a number: {summary}"))
}

/// The inverse summary's force maxima (`max_force`, `max_force_rigid`,
/// `max_force_difference`) are those of the written rows: computed by the same maxima of the
/// same f64 values, they agree to the last bit up to the CSV's round trip (exact: the CSV
/// writes the shortest text that reads back to the same f64).
pub fn assert_force_maxima(summary: &serde_json::Value, header: &[String], rows: &[Vec<f64>]) {
    for k in 1..=2 {
        let (f, fr) = (
            col(header, &format!("f{k}")),
            col(header, &format!("f{k}_rigid")),
        );
        let max = |g: &dyn Fn(&Vec<f64>) -> f64| rows.iter().map(g).fold(0.0, f64::max);
        let held = max(&|r| r[f].abs());
        let rigid = max(&|r| r[fr].abs());
        let diff = max(&|r| (r[f] - r[fr]).abs());
        let s = |key: &str| summary_figure(summary, &format!("/{key}/{}", k - 1));
        assert_eq!(s("max_force"), held, "max |f{k}|");
        assert_eq!(s("max_force_rigid"), rigid, "rigid max |f{k}|");
        assert_eq!(s("max_force_difference"), diff, "max |f{k} - f{k}_rigid|");
    }
}
