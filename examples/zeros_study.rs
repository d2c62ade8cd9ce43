//! The zeros of the linearized tip output along a scene's path (docs/stable.md):
//! `cargo run --release --example zeros_study -- SCENE [SAMPLES [FROM TO]]` prints, at SAMPLES + 1
//! times of [FROM, TO] (default 8 of [0, T]), the zeros with |Re| or |Im| below 1e4 1/s and the slowest unstable
//! and stable rates.
use flexlink::inverse::zeros::{path_zeros, slowest_rates};
use flexlink::model::Model;
use flexlink::scene::Scene;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let s = Scene::from_file(std::path::Path::new(&a[1])).expect("scene");
    let m = Model::from_robot(&s.robot).expect("model");
    let sv = s.solver.as_ref().expect("[solver]");
    let traj = s.trajectory.as_ref().expect("[trajectory]");
    let k: usize = a.get(2).map_or(8, |x| x.parse().expect("SAMPLES"));
    let from: f64 = a.get(3).map_or(0.0, |x| x.parse().expect("FROM"));
    let to: f64 = a.get(4).map_or(sv.duration, |x| x.parse().expect("TO"));
    for i in 0..=k {
        let t = from + (to - from) * i as f64 / k as f64;
        match path_zeros(&m, traj, s.robot.joints.branch, t) {
            Ok(z) => {
                let (u, st) = slowest_rates(&z);
                let shown: Vec<String> = z
                    .iter()
                    .filter(|z| z.im >= 0.0 && z.norm() < 1e4)
                    .map(|z| format!("{:.4}{:+.4}i", z.re, z.im))
                    .collect();
                println!(
                    "t = {t:.3}: sigma_u {u:?} sigma_s {st:?} ({} zeros) {}",
                    z.len(),
                    shown.join(" ")
                );
            }
            Err(e) => println!("t = {t:.3}: {e}"),
        }
    }
}
