//! `inverse::stable`: the stable inverse, `flexlink inverse`'s default (SPEC §2) — rows on the
//! grid extended to both windows, replayed by `flexlink simulate` from its first (negative)
//! row; the tip on the path to 0.1 mm over [0, T] in a replay at twice the solver's substeps
//! (the refined replay is the truth the solver did not see); the windows from the zeros;
//! deterministic under a 1e-9 change of the damping.

use crate::common::{bin, col, golden, read_csv, summary_json, temp_dir, temp_file, temp_text};
use flexlink::inverse::stable;
use flexlink::inverse::zeros::{WINDOW_DECAY, path_zeros, slowest_rates};
use flexlink::model::Model;
use flexlink::scene::Scene;

/// Runs `flexlink inverse SCENE` (default solver) and replays its forces with
/// `flexlink simulate --forces` at `refine` times its substeps; returns the summary, the
/// inverse rows and the replay's rows (both with their headers).
#[allow(clippy::type_complexity)]
fn solve_and_replay(
    scene: &std::path::Path,
    tag: &str,
    refine: usize,
) -> (
    serde_json::Value,
    (Vec<String>, Vec<Vec<f64>>),
    (Vec<String>, Vec<Vec<f64>>),
) {
    let d = temp_dir();
    let out = d.join(format!("{tag}_inverse.csv"));
    let o = bin()
        .args(["inverse", "--json"])
        .arg(scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
    let k = summary["substeps"].as_u64().unwrap() as usize;
    let rep = d.join(format!("{tag}_replay.csv"));
    let o = bin()
        .args(["simulate"])
        .arg(scene)
        .arg("--forces")
        .arg(&out)
        .args(["--substeps", &(refine * k).to_string(), "-o"])
        .arg(&rep)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (summary, read_csv(&out), read_csv(&rep))
}

/// The largest distance between the tips of two replays on the same rows \[m\].
fn tip_distance(a: &(Vec<String>, Vec<Vec<f64>>), b: &(Vec<String>, Vec<Vec<f64>>)) -> f64 {
    assert_eq!(a.1.len(), b.1.len());
    let (ax, ay, bx, by) = (
        col(&a.0, "tip_x"),
        col(&a.0, "tip_y"),
        col(&b.0, "tip_x"),
        col(&b.0, "tip_y"),
    );
    a.1.iter()
        .zip(&b.1)
        .map(|(r, s)| (r[ax] - s[bx]).hypot(r[ay] - s[by]))
        .fold(0.0, f64::max)
}

/// The largest distance of the replay's tip from the scene's path over [0, T] \[m\].
fn replay_tip_error(scene: &Scene, replay: &(Vec<String>, Vec<Vec<f64>>)) -> f64 {
    let traj = scene.trajectory.as_ref().unwrap();
    let duration = scene.solver.as_ref().unwrap().duration;
    let (h, rows) = replay;
    let (t, x, y) = (col(h, "t"), col(h, "tip_x"), col(h, "tip_y"));
    rows.iter()
        .filter(|r| r[t] >= 0.0 && r[t] <= duration + 1e-9)
        .map(|r| {
            let chi = traj.derivatives(r[t]).0;
            (chi[0] - r[x]).hypot(chi[1] - r[y])
        })
        .fold(0.0, f64::max)
}

#[test]
fn rr_rows_start_before_the_path_and_replay_on_it_from_the_first_row() {
    let path = golden("rr.toml");
    let scene = Scene::from_file(&path).unwrap();
    let (summary, (ih, inv), exact) = solve_and_replay(&path, "rr", 1);
    assert_eq!(summary["solver"], "stable");
    let pre = summary["pre_actuation"].as_f64().unwrap();
    let post = summary["post_actuation"].as_f64().unwrap();
    assert!(pre > 0.0 && post > 0.0, "{summary}");
    assert!(!summary["zeros"].as_array().unwrap().is_empty());
    assert_eq!(summary["stable"]["stop"], "converged", "{summary}");
    // by the simultaneous Newton solve, in at most 8 iterations (the target)
    assert_eq!(summary["stable"]["method"], "newton", "{summary}");
    assert!(
        summary["stable"]["iterations"].as_u64().unwrap() <= 8,
        "{summary}"
    );
    // the rows: −T_pre … T + T_post on the scene's grid
    let t = col(&ih, "t");
    assert!((inv[0][t] + pre).abs() < 1e-12, "{}", inv[0][t]);
    assert!((inv[inv.len() - 1][t] - 4.0 - post).abs() < 1e-9);
    assert_eq!(
        inv.len() - 1,
        summary["steps_total"].as_u64().unwrap() as usize
    );
    // the replay at the solver's substeps reproduces the rows from the first one
    let (rh, rep) = &exact;
    assert_eq!(rep.len(), inv.len());
    let (rx, ix) = (col(rh, "tip_x"), col(&ih, "tip_x"));
    for (a, b) in rep.iter().zip(&inv) {
        assert!((a[rx] - b[ix]).abs() < 1e-9, "t = {}", b[t]);
    }
    // the summary's figures: 0.1 mm on [0, T], self-check below 0.05 mm (issue targets)
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 1e-4,
        "{summary}"
    );
    assert!(summary["self_check"].as_f64().unwrap() < 5e-5, "{summary}");
    // the truth the solver did not see: the forces at twice its substeps
    let (_, _, refined) = solve_and_replay(&path, "rr2", 2);
    let e = replay_tip_error(&scene, &refined);
    assert!(e < 1e-4, "refined replay {e:e} m off the path");
}

/// The library solve on `scene` with its damping α scaled by `1 + eps`.
fn forces_with_alpha(text: &str, eps: f64) -> (Vec<[f64; 2]>, [f64; 2]) {
    let scene = Scene::from_str(text, "scene.toml").unwrap();
    let mut model = Model::from_robot(&scene.robot).unwrap();
    if let Some(d) = model.damping.as_mut() {
        d.alpha *= 1.0 + eps;
    }
    let steps = scene.solver.as_ref().unwrap().steps;
    let settings = flexlink::run::stable_settings(&scene, &model, steps).unwrap();
    let o = stable::solve(
        &model,
        scene.trajectory.as_ref().unwrap(),
        settings,
        &mut |_, _| {},
    )
    .unwrap();
    let rows = &o.horizon.inverse.rows;
    let rms = |k: usize| {
        (rows.iter().map(|r| r.f_rigid[k].powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
    };
    (rows.iter().map(|r| r.f).collect(), [rms(0), rms(1)])
}

/// The largest force change between the solves at α and α·(1 + 1e-9), in RMS rigid forces.
fn damping_sensitivity(name: &str) -> f64 {
    let text = std::fs::read_to_string(golden(name)).unwrap();
    let (a, scale) = forces_with_alpha(&text, 0.0);
    let (b, _) = forces_with_alpha(&text, 1e-9);
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            ((x[0] - y[0]) / scale[0])
                .abs()
                .max(((x[1] - y[1]) / scale[1]).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("{name}: the largest force change is {worst:e} of its scale");
    worst
}

#[test]
fn a_1e9_change_of_the_damping_moves_no_force_by_more_than_1e3_of_its_scale() {
    let worst = damping_sensitivity("rr.toml");
    assert!(worst < 1e-3, "a force moved by {worst:e} of its scale");
}

#[test]
#[ignore = "about 20 s; tools/test.sh stage 2"]
fn cpr_is_deterministic_under_a_1e9_change_of_the_damping() {
    let worst = damping_sensitivity("cpr.toml");
    assert!(worst < 1e-3, "a force moved by {worst:e} of its scale");
}

#[test]
fn the_windows_let_the_slowest_unstable_zero_decay_to_1e_minus_3() {
    // RR's slowest unstable rate hardly varies along its path (47–49 1/s), so the window from
    // the rates' lower quartile is ln(1000)/σ_u(0) to within a few per cent.
    let scene = Scene::from_file(&golden("rr.toml")).unwrap();
    let model = Model::from_robot(&scene.robot).unwrap();
    let traj = scene.trajectory.as_ref().unwrap();
    let sv = scene.solver.as_ref().unwrap();
    let w = stable::windows(
        &model,
        traj,
        scene.robot.joints.branch,
        sv.duration,
        sv.steps,
    )
    .unwrap();
    let z0 = path_zeros(&model, traj, scene.robot.joints.branch, 0.0).unwrap();
    let (u, s) = slowest_rates(&z0);
    let target = (1.0 / WINDOW_DECAY).ln();
    let pre = w.pre * u.unwrap();
    let post = w.post * s.unwrap();
    assert!((pre / target - 1.0).abs() < 0.05, "σ_u·T_pre = {pre}");
    assert!((post / target - 1.0).abs() < 0.05, "σ_s·T_post = {post}");
    assert_eq!(w.sizing, [stable::Sizing::Decay; 2]);
    assert_eq!(w.zeros, z0);
}

#[test]
fn the_scene_may_set_the_windows() {
    let text = std::fs::read_to_string(golden("rr.toml"))
        .unwrap()
        .replace("duration = 4.0", "duration = 0.5")
        .replace("steps = 400", "steps = 50")
        .replace(
            "[solver]",
            "[solver]\npre_actuation = 0.2\npost_actuation = 0.05",
        );
    let scene = temp_text("rr_windows.toml", &text);
    let (summary, (ih, inv), _) = solve_and_replay(&scene, "rr_windows", 1);
    assert_eq!(summary["pre_actuation"].as_f64().unwrap(), 0.2);
    assert_eq!(summary["post_actuation"].as_f64().unwrap(), 0.05);
    assert_eq!(summary["stable"]["windows"][0], "scene");
    assert_eq!(inv.len(), 20 + 50 + 5 + 1);
    assert!((inv[0][col(&ih, "t")] + 0.2).abs() < 1e-12);
}

/// Table 2's C_PR, the paper's scene whose causal inverse diverges in 0.04 s: tracked to
/// 0.1 mm, converged, and a refined replay within 0.1 mm of the path.
#[test]
#[ignore = "about 25 s; tools/test.sh stage 2"]
fn cpr_is_tracked_to_a_tenth_of_a_millimetre() {
    let path = golden("cpr.toml");
    let scene = Scene::from_file(&path).unwrap();
    let (summary, _, refined) = solve_and_replay(&path, "cpr", 2);
    assert_eq!(summary["stable"]["stop"], "converged", "{summary}");
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 1e-4,
        "{summary}"
    );
    assert!(summary["self_check"].as_f64().unwrap() < 5e-5, "{summary}");
    let e = replay_tip_error(&scene, &refined);
    assert!(e < 1e-4, "refined replay {e:e} m off the path");
}

/// Table 2's C_RP: its tip errors sit at the node captures of the paper's clamp (an impulse on
/// the nodes' w, w′), which no force can undo; held to the 0.5 mm of a held-out scene
/// (docs/stable.md: 0.34 mm, above the 0.1 mm asked).
#[test]
#[ignore = "about 10 s; tools/test.sh stage 2"]
fn crp_is_tracked_to_half_a_millimetre() {
    let path = golden("crp.toml");
    let scene = Scene::from_file(&path).unwrap();
    let (summary, _, refined) = solve_and_replay(&path, "crp", 2);
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 5e-4,
        "{summary}"
    );
    let e = replay_tip_error(&scene, &refined);
    assert!(e < 5e-4, "refined replay {e:e} m off the path");
}

/// C_RP with the hub-aligned link 2 (golden/scenes/crp_aligned.toml): no node captures, so the
/// solve converges and the path is tracked to 0.1 mm in a refined replay.
#[test]
#[ignore = "about 10 s; tools/test.sh stage 2"]
fn crp_aligned_is_tracked_to_a_tenth_of_a_millimetre() {
    let summary =
        assert_converged_to_a_tenth_of_a_millimetre(&golden("crp_aligned.toml"), "crp_aligned");
    assert_eq!(summary["stable"]["method"], "newton", "{summary}");
    assert!(
        summary["stable"]["iterations"].as_u64().unwrap() <= 8,
        "{summary}"
    );
}

/// C_RP with the hub-aligned link 2 and no damping (the zero dynamics' marginal pairs): the
/// Newton solve converges, and its refined replay stays within 0.1 mm of the path (the
/// issue's target for undamped arms).
#[test]
#[ignore = "about 10 s; tools/test.sh stage 2"]
fn undamped_crp_aligned_is_tracked_by_the_newton_solve() {
    let text = std::fs::read_to_string(golden("crp_aligned.toml")).unwrap();
    let undamped = text
        .lines()
        .map(|l| match l.split('=').next().map(str::trim) {
            Some("alpha") | Some("beta") => format!("{} = 0.0", l.split('=').next().unwrap()),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(undamped, text);
    let dir = std::env::temp_dir().join(format!("flexlink_undamped_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("crp_aligned_undamped.toml");
    std::fs::write(&path, undamped).unwrap();
    let scene = Scene::from_file(&path).unwrap();
    let (summary, _, refined) = solve_and_replay(&path, "crp_aligned_undamped", 2);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(summary["stable"]["stop"], "converged", "{summary}");
    assert_eq!(summary["stable"]["method"], "newton", "{summary}");
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 1e-4,
        "{summary}"
    );
    let e = replay_tip_error(&scene, &refined);
    assert!(e < 1e-4, "refined replay {e:e} m off the path");
}

/// The stable inverse of the scene at `path` converges, and its output and its refined replay
/// stay within 0.1 mm of the path. For the hub-aligned link 2 (which converges in n) the forces
/// are also replayed through the same arm with 2n elements, at the refined substeps, and stay
/// within 0.1 mm: the answer belongs to the arm, not to its mesh.
fn assert_converged_to_a_tenth_of_a_millimetre(
    path: &std::path::Path,
    name: &str,
) -> serde_json::Value {
    let scene = Scene::from_file(path).unwrap();
    let (summary, _, refined) = solve_and_replay(path, name, 2);
    assert_eq!(summary["stable"]["stop"], "converged", "{summary}");
    assert!(
        summary["max_tip_error"].as_f64().unwrap() < 1e-4,
        "{summary}"
    );
    let e = replay_tip_error(&scene, &refined);
    assert!(e < 1e-4, "refined replay {e:e} m off the path");
    if scene.robot.link2.hub == flexlink::robot::Hub::Aligned {
        let n = scene.robot.link2.elements;
        let text = std::fs::read_to_string(path)
            .unwrap()
            .replace(&format!("elements = {n}"), &format!("elements = {}", 2 * n));
        let finer = temp_text(&format!("{name}_2n.toml"), &text);
        assert_eq!(
            Scene::from_file(&finer).unwrap().robot.link2.elements,
            2 * n
        );
        let k = summary["substeps"].as_u64().unwrap() as usize;
        let rep = temp_file(&format!("{name}_2n_replay.csv"));
        let o = bin()
            .args(["simulate"])
            .arg(&finer)
            .arg("--forces")
            .arg(temp_dir().join(format!("{name}_inverse.csv")))
            .args(["--substeps", &(2 * k).to_string(), "-o"])
            .arg(&rep)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let finer_rows = read_csv(&rep);
        let e2 = replay_tip_error(&scene, &finer_rows);
        let moved = tip_distance(&refined, &finer_rows);
        eprintln!(
            "{name}: replay at n = {n} {e:.3e} m, at n = {} {e2:.3e} m off the path; the tips {moved:.3e} m apart",
            2 * n
        );
        assert!(
            e2 < 1e-4,
            "replay with {} elements {e2:e} m off the path",
            2 * n
        );
        // the mesh's part of the answer: a tenth of the tolerance
        assert!(moved < 1e-5, "the tips at n and 2n {moved:e} m apart");
    }
    summary
}

/// PP with the hub-aligned link 2: the rigid forces' open loop drifts out of the link (both
/// joints free translations, the configurational force of the aligned hub), so the prefixes are
/// solved first (`stable::CONTINUATION`); converged, tracked to 0.1 mm in a refined
/// replay.
#[test]
#[ignore = "about 30 s; tools/test.sh stage 2"]
fn pp_aligned_is_tracked_after_the_prefixes() {
    let d = temp_dir();
    // pp.toml names the paper's node clamp; without the key the hub is aligned (SPEC §1).
    let text = std::fs::read_to_string(golden("pp.toml"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("hub ="))
        .collect::<Vec<_>>()
        .join("\n");
    let path = d.join("pp_aligned.toml");
    std::fs::write(&path, text).unwrap();
    let scene = Scene::from_file(&path).unwrap();
    assert_eq!(scene.robot.link2.hub, flexlink::robot::Hub::Aligned);
    assert_converged_to_a_tenth_of_a_millimetre(&path, "pp_aligned");
}

#[test]
fn a_window_from_the_zeros_ends_where_the_path_continued_leaves_the_workspace() {
    // RR along a line towards its inner workspace boundary |χ| = |L1 − L2| = 0.1 m: valid on
    // [0, 0.2] s, continued back it leaves the workspace between t = −0.05 and −0.06 s,
    // before the 0.14 s the zeros ask for.
    let text = std::fs::read_to_string(golden("rr.toml")).unwrap();
    let a = text.find("[trajectory]").unwrap();
    let b = a + text[a..].find("\n[").unwrap();
    let text = format!(
        "{}[trajectory]\nkind = \"expr\"\nx = \"0.2 + 2*t\"\ny = \"0.05\"{}",
        &text[..a],
        &text[b..]
    )
    .replace("duration = 4.0", "duration = 0.2")
    .replace("steps = 400", "steps = 20");
    let scene = temp_text("rr_cut.toml", &text);
    let out = temp_dir().join("rr_cut.csv");
    let o = bin()
        .args(["inverse", "--json"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the window before 0 is cut to 0.05 s"),
        "{err}"
    );
    let summary = summary_json(&String::from_utf8(o.stdout).unwrap());
    assert_eq!(summary["stable"]["windows"][0], "truncated", "{summary}");
    assert_eq!(summary["pre_actuation"].as_f64().unwrap(), 0.05);
}

/// SPEC §1: a P joint 2 is hub-aligned by default, and `hub = "nodes"` (the paper's clamp) is
/// one key away. With it, C_RP's stable solve stalls at the node releases and captures, and the
/// warning names them: the grid rows at which d2 of the written rows crosses a node's threshold
/// L2 − k·L2/n (computed here from the rows, not by the model's clamp), falling for a capture
/// and rising for a release.
#[test]
fn the_node_clamp_warns_with_its_hub_events_and_aligned_is_the_default() {
    let nodes = Scene::from_file(&golden("crp.toml")).unwrap();
    assert_eq!(nodes.robot.link2.hub, flexlink::robot::Hub::Nodes);
    let text = std::fs::read_to_string(golden("crp.toml")).unwrap();
    let unnamed: String = text
        .lines()
        .filter(|l| !l.starts_with("hub ="))
        .collect::<Vec<_>>()
        .join("\n");
    let default = Scene::from_str(&unnamed, "crp_default.toml").unwrap();
    assert_eq!(default.robot.link2.hub, flexlink::robot::Hub::Aligned);

    let out = temp_file("crp_nodes_inverse.csv");
    let o = bin()
        .args(["inverse"])
        .arg(golden("crp.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    let (header, rows) = read_csv(&out);
    let (t, d2) = (col(&header, "t"), col(&header, "q2"));
    let (l2, n) = (nodes.robot.link2.length, nodes.robot.link2.elements);
    let inside = |d2: f64| {
        (0..=n)
            .filter(|&k| k as f64 * l2 / n as f64 <= l2 - d2)
            .count()
    };
    let (mut releases, mut captures) = (vec![], vec![]);
    for w in rows.windows(2) {
        match inside(w[1][d2]).cmp(&inside(w[0][d2])) {
            std::cmp::Ordering::Less => releases.push(w[1][t]),
            std::cmp::Ordering::Greater => captures.push(w[1][t]),
            std::cmp::Ordering::Equal => {}
        }
    }
    assert!(
        !releases.is_empty() && !captures.is_empty(),
        "C_RP's path crosses nodes"
    );
    let list = |ts: &[f64]| {
        ts.iter()
            .map(|&x| flexlink::expr::Short(x).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let line = stderr
        .lines()
        .find(|l| l.contains("link2.hub = \"nodes\""))
        .unwrap_or_else(|| panic!("no node-clamp warning in {stderr}"));
    assert!(
        line.contains(&format!("releases nodes at t = {} s", list(&releases)))
            && line.contains(&format!("captures them at t = {} s", list(&captures))),
        "{line}"
    );
}
