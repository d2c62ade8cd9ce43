//! Golden snapshots (issue 7): for every scene of `golden/scenes/` (top level, `forward/`,
//! `extreme/`), one reviewed JSON snapshot under `golden/snapshots/` holding
//! - `check`: the resolved model (`flexlink check --json`, the scene path reduced to its name);
//! - `matrices` at two fixed states: at rest at the trajectory's start (u = 0, Q̇ = 0) and a
//!   deflected, moving state (u_i = 0.01·sin i · L2/0.8 m or rad, Q̇_i = 0.3·cos(i + 1)):
//!   the joint rows of M, the first eight diagonal entries of M, K, D, the first eight of C·Q̇,
//!   the tip and the Frobenius norms (a full matrix is a snapshot nobody reviews);
//! - `rigid`: the rigid inverse dynamics on the scene's grid (final state and force, maxima);
//! - `simulate`: a forward run as the suite runs it (the scene's `[drive]`, else the open-loop
//!   rigid forces of its trajectory): rows, where and why it stopped, final state, maxima,
//!   energy bookkeeping;
//! - `inverse`: the paper's algorithm along the trajectory: where and why it stopped, failed
//!   steps, forward integrations, maxima.
//!
//! # Rounding, and why rounding-level changes cannot break a snapshot
//! Well-conditioned quantities (check, matrices, rigid) are rounded to [`SMOOTH_DIGITS`] = 6
//! significant digits, forward runs to [`SIMULATE_DIGITS`] = 4 (Newton's tolerance), an inverse run that completes to
//! [`INVERSE_DIGITS`] = 4; one that stops (the paper's algorithm diverges on C_PR, C_RP) is
//! pinned by the cause's kind alone (see `inverse_part`: its stop time and maxima are not
//! meaningful to a rounding-level or Newton-path change). Entries below [`ZERO_FLOOR`] × the largest entry of their matrix are
//! written 0 (analytic zeros that come out as rounding noise). A perturbation of relative size
//! η changes a value rounded to d digits only if the value lies within η of a rounding
//! boundary, probability ≈ 2η·10^d: for η = 1e-15 (a re-ordered sum) and d = 6, 2e-9 per
//! number, and the ~2 000 numbers here give 4e-6 — unless a run amplifies η, or the value
//! sits exactly on a boundary: inputs are short decimals, so entries such as m2·L2²·… are
//! often exact decimal ties (0.009615015 to 6 digits). Rounding is therefore done in two steps,
//! first to [`PRE_DIGITS`] = 12 digits, which maps 0.00961501499999999 and 0.00961501500000001
//! to the same decimal, then to d digits from that decimal (deterministic). Each test
//! measures that amplification instead of assuming it: each scene is re-run
//! with its link-2 mass per length, Young's modulus and payload scaled by (1 + 4ε) (ε the
//! machine epsilon: the size of change a different evaluation order makes) and its rounded
//! summary must equal the unperturbed one, so a snapshot that would flip under the lead's
//! re-ordered kernels fails here first, not on their branch.
//!
//! # Shortened runs
//! The inverse is run over at most [`INVERSE_HORIZON`] = 0.3 s of each scene (the steps scaled to
//! keep Δt): the paper's algorithm diverges on C_PR at 0.05 s and on C_RP at 0.27 s, and a full
//! C_RP run costs 4 s; the forward runs cover the whole scene.
//!
//! To accept a reviewed change: `INSTA_UPDATE=always cargo test --release --test golden`, then
//! review `git diff golden/snapshots`.

mod common;

use common::golden;
use flexlink::model::Model;
use flexlink::output::{check, matrices};
use flexlink::rigid::rigid_trajectory;
use flexlink::run::{self, InverseSolver};
use flexlink::scene::Scene;
use serde_json::{Value, json};
use std::path::Path;

/// Significant digits of well-conditioned quantities.
const SMOOTH_DIGITS: usize = 6;
/// Significant digits of a forward run: Newton stops at a tolerance, so a perturbation can
/// change an iteration count and a result by up to it (seen at the 6th digit of the work on the
/// stiff scene).
const SIMULATE_DIGITS: usize = 4;
/// Digits of the first rounding step (see [`round`]).
const PRE_DIGITS: usize = 12;
/// Significant digits of an inverse run that completes.
const INVERSE_DIGITS: usize = 4;
/// Relative floor below which a matrix entry is written 0: 1e-9 of the matrix's largest entry
/// (rounding noise of exact zeros is ~1e-16 of it; physical entries are far above 1e-9).
const ZERO_FLOOR: f64 = 1e-9;
/// Longest inverse run \[s\].
const INVERSE_HORIZON: f64 = 0.3;
/// Entries of a diagonal or vector kept.
const KEEP: usize = 8;

fn round(x: f64, digits: usize) -> Value {
    if x == 0.0 || !x.is_finite() {
        return if x.is_finite() {
            Value::from(0.0)
        } else {
            Value::from(format!("{x}"))
        };
    }
    // First to PRE_DIGITS (absorbs rounding noise, and makes an exact decimal tie such as
    // 0.009615015 the same number on both sides of it), then to `digits` from that.
    let pre: f64 = format!("{x:.*e}", PRE_DIGITS - 1).parse().unwrap_or(x);
    let r: f64 = format!("{pre:.*e}", digits - 1).parse().unwrap_or(x);
    Value::from(r)
}

fn round_all(v: &[f64], digits: usize, floor: f64) -> Value {
    Value::from(
        v.iter()
            .map(|&x| {
                if x.abs() < floor {
                    Value::from(0.0)
                } else {
                    round(x, digits)
                }
            })
            .collect::<Vec<_>>(),
    )
}

/// The scene, with its link-2 constants scaled by `1 + eta`.
fn load(rel: &str, eta: f64) -> (Scene, Model) {
    let mut s = Scene::from_file(&golden(rel)).unwrap();
    s.robot.link2.mass_per_length *= 1.0 + eta;
    s.robot.link2.youngs_modulus *= 1.0 + eta;
    if let Some(p) = s.robot.payload.as_mut() {
        p.mass *= 1.0 + eta;
    }
    let m = Model::from_robot(&s.robot).unwrap();
    (s, m)
}

/// `text` with every decimal number in it rounded to [`SMOOTH_DIGITS`] (the check report
/// prints values at full precision, e.g. E·I = 0.0040000000000000036 N·m²).
fn round_in_text(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let (mut out, mut i) = (String::new(), 0);
    while i < chars.len() {
        let c = chars[i];
        let starts = c.is_ascii_digit() && (i == 0 || !chars[i - 1].is_alphanumeric());
        if !starts {
            out.push(c);
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len()
            && (chars[j].is_ascii_digit()
                || chars[j] == '.'
                || ((chars[j] == 'e' || chars[j] == 'E')
                    && j + 1 < chars.len()
                    && (chars[j + 1].is_ascii_digit() || chars[j + 1] == '-')))
        {
            j += if chars[j] == 'e' || chars[j] == 'E' {
                2
            } else {
                1
            };
        }
        let token: String = chars[i..j.min(chars.len())].iter().collect();
        match token.parse::<f64>() {
            Ok(x) if token.contains('.') || token.contains('e') => out.push_str(&format!(
                "{}",
                round(x, SMOOTH_DIGITS).as_f64().unwrap_or(x)
            )),
            _ => out.push_str(&token),
        }
        i = j.min(chars.len());
    }
    out
}

fn round_strings(v: &mut Value) {
    match v {
        Value::String(s) => *s = round_in_text(s),
        Value::Array(a) => a.iter_mut().for_each(round_strings),
        Value::Object(o) => o.values_mut().for_each(round_strings),
        _ => {}
    }
}

fn check_part(s: &Scene, m: &Model) -> Value {
    let mut r = serde_json::to_value(check::report(s, m)).unwrap();
    round_strings(&mut r);
    r["scene"] = Value::from(
        Path::new(&s.source)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string(),
    );
    if let Some(le) = r["element_length"].as_f64() {
        r["element_length"] = round(le, SMOOTH_DIGITS);
    }
    // The zeros: eigenvalues of a non-normal matrix, with clusters (the stiff scene's near
    // −144 1/s) that a rounding-level perturbation moves in the third digit; the snapshot
    // keeps their count (2u − 4), tests/inverse/zeros.rs checks their values against the
    // transfer matrix, and their summary line is left out.
    if let Some(n) = r.get("zeros").and_then(|z| z.as_array()).map(|z| z.len()) {
        r["zeros"] = json!(n);
    }
    if let Some(t) = r.get_mut("tasks").and_then(|t| t.as_array_mut()) {
        t.retain(|l| {
            !l.as_str()
                .is_some_and(|l| l.starts_with("tip-output zeros"))
        });
    }
    r
}

fn matrices_at(m: &Model, q: Vec<f64>, qd: Vec<f64>) -> Value {
    let out = match matrices::matrices(m, &matrices::State { q, qd }) {
        Ok(o) => o,
        Err(e) => return json!({ "error": e.to_string() }),
    };
    let n = out.m.len();
    let part = |a: &Vec<Vec<f64>>| {
        let max = a.iter().flatten().fold(0.0f64, |x, y| x.max(y.abs()));
        let floor = ZERO_FLOOR * max;
        let diag: Vec<f64> = (0..n.min(KEEP)).map(|i| a[i][i]).collect();
        let frob = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
        (diag, floor, frob)
    };
    let (md, mf, mn) = part(&out.m);
    let (kd, kf, kn) = part(&out.k);
    let (dd, df, dn) = part(&out.d);
    let cmax = out.coriolis.iter().fold(0.0f64, |x, y| x.max(y.abs()));
    let joint_rows: Vec<Value> = (0..2.min(n))
        .map(|r| round_all(&out.m[r][..n.min(KEEP)], SMOOTH_DIGITS, mf))
        .collect();
    json!({
        "active": out.active,
        "M_joint_rows": joint_rows,
        "M_diag": round_all(&md, SMOOTH_DIGITS, mf),
        "K_diag": round_all(&kd, SMOOTH_DIGITS, kf),
        "D_diag": round_all(&dd, SMOOTH_DIGITS, df),
        "coriolis": round_all(&out.coriolis[..n.min(KEEP)], SMOOTH_DIGITS, ZERO_FLOOR * cmax),
        "tip": round_all(&out.tip, SMOOTH_DIGITS, 1e-12),
        "norms": round_all(&[mn, kn, dn], SMOOTH_DIGITS, 0.0),
    })
}

fn matrices_part(s: &Scene, m: &Model) -> Value {
    let n = m.dofs();
    let (q0, _) = run::forward_start(s, m).unwrap_or(([0.0; 2], [0.0; 2]));
    let mut rest = vec![0.0; n];
    rest[..2].copy_from_slice(&q0);
    let scale = m.geometry.l2 / 0.8;
    let moving: Vec<f64> = (0..n)
        .map(|i| {
            if i < 2 {
                q0[i]
            } else {
                0.01 * (i as f64).sin() * scale
            }
        })
        .collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 + 1.0).cos()).collect();
    json!({
        "rest": matrices_at(m, rest, vec![0.0; n]),
        "moving": matrices_at(m, moving, qd),
    })
}

fn rigid_part(s: &Scene, m: &Model) -> Value {
    let (Some(traj), Some(sv)) = (&s.trajectory, &s.solver) else {
        return Value::Null;
    };
    match rigid_trajectory(
        &m.rigid(),
        traj,
        s.robot.joints.branch,
        sv.duration,
        sv.steps,
    ) {
        Err(e) => json!({ "error": e.to_string() }),
        Ok(rows) => {
            let last = rows.last().unwrap();
            let max = |f: &dyn Fn(&flexlink::rigid::RigidRow) -> f64| {
                round(
                    rows.iter().map(f).fold(0.0, |a, b| a.max(b.abs())),
                    SMOOTH_DIGITS,
                )
            };
            json!({
                "rows": rows.len(),
                "final_q": round_all(&last.state.q, SMOOTH_DIGITS, 1e-12),
                "final_f": round_all(&last.f, SMOOTH_DIGITS, 1e-12),
                "max_abs_f1": max(&|r| r.f[0]),
                "max_abs_f2": max(&|r| r.f[1]),
                "max_abs_q1d": max(&|r| r.state.qd[0]),
                "max_abs_q2d": max(&|r| r.state.qd[1]),
            })
        }
    }
}

fn simulate_part(s: &Scene, m: &Model) -> Value {
    let Some(sv) = &s.solver else {
        return Value::Null;
    };
    let method = flexlink::integrate::Method::from_settings(&sv.integration);
    let drive = match run::forward_drive(s, m) {
        Ok(d) => d,
        Err(e) => return json!({ "setup_error": setup_kind(&e) }),
    };
    let k = run::substeps(s, m, sv, sv.steps);
    let (o, _) = run::forward(s, m, &drive, method, sv.steps, k).unwrap();
    let last = o.rows.last().unwrap();
    let d = SIMULATE_DIGITS;
    let max = |f: &dyn Fn(&flexlink::simulate::Row) -> f64| {
        round(o.rows.iter().map(f).fold(0.0, |a, b| a.max(b.abs())), d)
    };
    json!({
        "substeps": k,
        "rows": o.rows.len(),
        "t_stop": round(last.t, SMOOTH_DIGITS),
        "stop": o.failure.as_ref().map(run::forward_stop_kind),
        "final_q": round_all(&last.q, d, 1e-12),
        "final_tip": round_all(&last.tip, d, 1e-12),
        "final_w_tip": round(last.w_tip, d),
        "final_energy": round(last.energy, d),
        "max_abs_w_tip": max(&|r| r.w_tip),
        "max_abs_slope_tip": max(&|r| r.slope_tip),
        "work": round(o.work, d),
        "dissipation": round(o.dissipation, d),
        "hub_events": o.events.len(),
    })
}

/// The kind of a setup error, and for an IK error the time it names (a grid time).
fn setup_kind(e: &run::RunError) -> Value {
    match e {
        run::RunError::Ik { cause: source, .. } => {
            let t = match source {
                flexlink::rigid::IkError::OutsideWorkspace { t, .. }
                | flexlink::rigid::IkError::Singular { t, .. } => *t,
                _ => f64::NAN,
            };
            json!({ "kind": "ik", "t": round(t, SMOOTH_DIGITS) })
        }
        _ => Value::from("setup"),
    }
}

fn inverse_part(s: &Scene, m: &Model) -> Value {
    let (Some(_), Some(sv)) = (&s.trajectory, &s.solver) else {
        return Value::Null;
    };
    let mut s = s.clone();
    let dt = sv.duration / sv.steps as f64;
    let steps = sv
        .steps
        .min((INVERSE_HORIZON / dt).round().max(1.0) as usize);
    if let Some(sv) = s.solver.as_mut() {
        sv.duration = dt * steps as f64;
        sv.steps = steps;
    }
    let eps = sv.bisection.epsilon;
    let (o, _) = run::inverse(&s, m, InverseSolver::Bisection, steps, eps).unwrap();
    if let Some(f) = &o.failure {
        // A run that stops (the paper's algorithm diverges on most of these scenes): its cause
        // only. Where it stops and the maxima on the way follow Newton's path through a wild
        // regime (trial forces many times the rigid ones on a coarse substep, where the step
        // equations can have several roots): a better Newton predictor moved these stops by a
        // grid step and the maxima by tens of per cent, with the model unchanged.
        return json!({
            "steps": steps,
            "stop": run::inverse_stop_kind(f),
        });
    }
    let d = INVERSE_DIGITS;
    let max = |f: &dyn Fn(&flexlink::inverse::InverseRow) -> f64| {
        round(o.rows.iter().map(f).fold(0.0, |a, b| a.max(b.abs())), d)
    };
    json!({
        "steps": steps,
        "rows": o.rows.len(),
        "t_stop": round(o.rows.last().map_or(0.0, |r| r.t), SMOOTH_DIGITS),
        "stop": null,
        "failed_steps": o.failed_steps,
        "forward_integrations": o.forward_integrations,
        "max_delta": round(o.max_delta(), d),
        "max_tip_error": round(o.max_tip_error(), d),
        "max_abs_w_tip": max(&|r| r.w_tip),
        "max_abs_f1": max(&|r| r.f[0]),
        "max_abs_f2": max(&|r| r.f[1]),
    })
}

fn summary(rel: &str, eta: f64) -> Value {
    let (s, m) = load(rel, eta);
    json!({
        "check": check_part(&s, &m),
        "matrices": matrices_part(&s, &m),
        "rigid": rigid_part(&s, &m),
        "simulate": simulate_part(&s, &m),
        "inverse": inverse_part(&s, &m),
    })
}

/// The snapshot of `rel`, after checking that a rounding-level perturbation (4 ulps of the
/// link-2 constants, see the module documentation) leaves it unchanged.
fn snapshot(rel: &str) {
    let name = rel.trim_end_matches(".toml").replace('/', "__");
    let v = summary(rel, 0.0);
    let mut d = vec![];
    diff(&v, &summary(rel, 4.0 * f64::EPSILON), String::new(), &mut d);
    assert!(
        d.is_empty(),
        "{rel}: a rounding-level perturbation changes its snapshot: {d:?}"
    );
    insta::with_settings!({
        snapshot_path => "../golden/snapshots",
        prepend_module_to_snapshot => false,
        description => format!("golden summary of golden/scenes/{rel} (tests/golden.rs)"),
        omit_expression => true,
    }, {
        insta::assert_json_snapshot!(name, v);
    });
}

/// Every scene file the snapshots cover (top level, forward/, extreme/).
fn all_scenes() -> Vec<String> {
    let mut v = vec![];
    for dir in ["", "forward", "extreme"] {
        let d = golden(dir);
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let f = p.file_name().unwrap().to_string_lossy().to_string();
                v.push(if dir.is_empty() {
                    f
                } else {
                    format!("{dir}/{f}")
                });
            }
        }
    }
    v.sort();
    v
}

/// The paths (and values) where `a` and `b` differ.
fn diff(a: &Value, b: &Value, path: String, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                diff(
                    v,
                    y.get(k).unwrap_or(&Value::Null),
                    format!("{path}.{k}"),
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(v, w, format!("{path}[{i}]"), out);
            }
        }
        _ if a != b => out.push(format!("{path}: {a} vs {b}")),
        _ => {}
    }
}

macro_rules! golden {
    ($($test:ident => $rel:literal,)*) => {
        $(#[test] fn $test() { snapshot($rel); })*

        /// Every scene file has its test above (a new scene must be added to the list).
        #[test]
        fn every_scene_is_covered() {
            let listed: Vec<String> = vec![$($rel.to_string()),*];
            let mut listed_sorted = listed.clone();
            listed_sorted.sort();
            assert_eq!(listed_sorted, all_scenes());
        }

    };
}

golden! {
    cpr => "cpr.toml",
    crp => "crp.toml",
    crp_aligned => "crp_aligned.toml",
    pp => "pp.toml",
    rr => "rr.toml",
    spinup => "forward/spinup.toml",
    extreme_d2_full => "extreme/d2_full.toml",
    extreme_d2_push => "extreme/d2_push.toml",
    extreme_d2_zero => "extreme/d2_zero.toml",
    extreme_fast => "extreme/fast.toml",
    extreme_flexible => "extreme/flexible.toml",
    extreme_heavy_payload => "extreme/heavy_payload.toml",
    extreme_no_damping => "extreme/no_damping.toml",
    extreme_no_payload => "extreme/no_payload.toml",
    extreme_outside => "extreme/outside.toml",
    extreme_rr_stretched => "extreme/rr_stretched.toml",
    extreme_stiff => "extreme/stiff.toml",
}
