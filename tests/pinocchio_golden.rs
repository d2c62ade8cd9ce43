//! The rigid limit against Pinocchio, without Python: `golden/pinocchio/*.json` were written by
//! `tools/pinocchio_check.py golden` (Pinocchio's CRBA, RNEA and frame Jacobians of the robot
//! built there joint by joint; package versions in each file). CI also runs the live check.
//!
//! For each stored state: the rigid model's M, C·q̇, G, the tip and its Jacobian, and the rigid
//! inverse dynamics f = M q̈ + C q̇ + α M q̇ − G, at 1e-12 relative to each field's largest value
//! in the file (both sides are exact up to rounding).

use flexlink::ad::{partial, seed};
use flexlink::model::Model;
use flexlink::rigid::{JointState, rigid_force};
use flexlink::scene::Scene;
use serde_json::Value;
use std::path::Path;

/// Both sides are closed-form up to rounding in sums of a few terms: 1e-12 relative.
const TOL: f64 = 1e-12;

fn vec2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn rigid_model_matches_pinocchio_golden() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(root.join("golden/pinocchio"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "golden files present: {files:?}");
    for file in files {
        let g: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let scene = Scene::from_file(&root.join(g["scene"].as_str().unwrap())).unwrap();
        let model = Model::from_robot(&scene.robot).unwrap();
        let rigid = model.rigid();
        let states = g["states"].as_array().unwrap();
        // Per-field scales over the file.
        let scale = |field: &str| {
            states.iter().fold(1e-300f64, |s, st| {
                st[field].as_array().unwrap().iter().fold(s, |s, x| {
                    let v = x.as_array().map_or_else(
                        || x.as_f64().unwrap().abs(),
                        |r| {
                            r.iter()
                                .fold(0.0f64, |a, y| a.max(y.as_f64().unwrap().abs()))
                        },
                    );
                    s.max(v)
                })
            })
        };
        let (sm, snle, sg, sf, stip) = (
            scale("M"),
            scale("nle"),
            scale("gravity"),
            scale("rnea"),
            scale("tip"),
        );
        for (i, st) in states.iter().enumerate() {
            let (q, qd, qdd) = (vec2(&st["q"]), vec2(&st["qd"]), vec2(&st["qdd"]));
            let e = rigid.evaluate(&q, &qd);
            let ctx = format!("{} state {i}", file.display());
            for r in 0..2 {
                for c in 0..2 {
                    let want = st["M"][r][c].as_f64().unwrap();
                    assert!(
                        (e.mass[(r, c)] - want).abs() <= TOL * sm,
                        "{ctx}: M[{r}][{c}] {} vs {want}",
                        e.mass[(r, c)]
                    );
                }
                let nle = st["nle"][r].as_f64().unwrap();
                assert!(
                    (e.coriolis[r] - nle).abs() <= TOL * snle.max(sm),
                    "{ctx}: C·q̇[{r}] {} vs {nle}",
                    e.coriolis[r]
                );
                // Pinocchio's rnea(q, 0, 0) is the force that holds gravity: −G.
                let grav = st["gravity"][r].as_f64().unwrap();
                assert!(
                    (-e.gravity[r] - grav).abs() <= TOL * sg.max(sm),
                    "{ctx}: G[{r}]"
                );
            }
            let f = rigid_force(&rigid, &JointState { q, qd, qdd });
            for r in 0..2 {
                let want =
                    st["rnea"][r].as_f64().unwrap() + st["joint_damping"][r].as_f64().unwrap();
                assert!(
                    (f[r] - want).abs() <= TOL * sf,
                    "{ctx}: f{} {} vs {want}",
                    r + 1,
                    f[r]
                );
            }
            let tip = model.geometry.rigid_tip(q[0], q[1]);
            let want = vec2(&st["tip"]);
            assert!(
                (tip[0] - want[0]).hypot(tip[1] - want[1]) <= TOL * stip,
                "{ctx}: tip"
            );
            let tj = model
                .geometry
                .rigid_tip(seed::<2, _>(q[0], 0), seed::<2, _>(q[1], 1));
            for r in 0..2 {
                for c in 0..2 {
                    let want = st["tip_jacobian"][r][c].as_f64().unwrap();
                    assert!(
                        (partial(&tj[r], c) - want).abs() <= TOL * stip.max(1.0),
                        "{ctx}: J[{r}][{c}]"
                    );
                }
            }
        }
    }
}
