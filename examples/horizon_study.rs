//! Convergence and timing study of the whole-horizon inverse (docs/horizon.md, "Whole-horizon
//! inverse"): `cargo run --release --example horizon_study -- SCENE K LAMBDA CAP [PRE [REG [W]]]`
//! (REG `rigid` or `smooth`, default the CLI's, `Regularization::DEFAULT`)
//! prints each accepted Levenberg–Marquardt cost with its wall time, then the figures of the
//! solve at K substeps per grid step (tip error max / after 0.5 s / RMS, max |w_tip|, the
//! refined replay difference). `PRE_START=rest` starts a pre-actuated solve at rest (default:
//! from the path, `horizon::PreStart::Path`).
use flexlink::inverse::horizon::{Regularization, Settings, solve};
use flexlink::model::Model;
use flexlink::scene::Scene;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        eprintln!("usage: horizon_study SCENE K LAMBDA CAP [PRE [REG [W]]]");
        std::process::exit(2);
    }
    let s = Scene::from_file(std::path::Path::new(&a[1])).expect("scene");
    let m = Model::from_robot(&s.robot).expect("model");
    let sv = s.solver.as_ref().expect("[solver]");
    let traj = s.trajectory.as_ref().expect("[trajectory]");
    let settings = Settings {
        duration: sv.duration,
        steps: sv.steps,
        branch: s.robot.joints.branch,
        substeps: a[2].parse().expect("K"),
        rho_inf: sv.integration.rho_inf,
        lambda: a[3].parse().expect("LAMBDA"),
        regularization: a.get(6).map_or(Regularization::DEFAULT, |r| {
            Regularization::NAMED
                .iter()
                .find(|(n, _)| n == r)
                .map(|(_, v)| *v)
                .expect("REG: rigid or smooth")
        }),
        pre_actuation: a.get(5).map_or(0.0, |p| p.parse().expect("PRE")),
        pre_start: match std::env::var("PRE_START").as_deref() {
            Ok("rest") => flexlink::inverse::horizon::PreStart::Rest,
            _ => flexlink::inverse::horizon::PreStart::Path,
        },
        max_iterations: a[4].parse().expect("CAP"),
        continuation: a
            .get(7)
            .map_or(flexlink::inverse::horizon::DEFAULT_CONTINUATION, |w| {
                w.parse().expect("W")
            }),
    };
    let t0 = std::time::Instant::now();
    let h = solve(&m, traj, settings, &mut |k, c| {
        eprintln!("{k:3} {c:.6e} {:.3} s", t0.elapsed().as_secs_f64())
    });
    let wall = t0.elapsed().as_secs_f64();
    let rows = &h.inverse.rows;
    let e: Vec<f64> = rows.iter().map(|r| r.tip_error).collect();
    let after = rows
        .iter()
        .filter(|r| r.t >= 0.5)
        .map(|r| r.tip_error)
        .fold(0.0, f64::max);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let w = rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max);
    let tip_cost: f64 = rows[1..].iter().map(|r| r.tip_error * r.tip_error).sum();
    let mut band = [0.0f64; 5];
    for r in rows {
        let b = match r.t {
            t if t < 0.5 => 0,
            t if t < 1.0 => 1,
            t if t < 2.0 => 2,
            t if t < 3.0 => 3,
            _ => 4,
        };
        band[b] = band[b].max(r.tip_error);
    }
    println!(
        "final cost {:.4e} m^2: tip part {tip_cost:.4e}, penalty part {:.4e}; max per [0,.5) [.5,1) [1,2) [2,3) [3,4]: {:.2?} mm",
        h.costs.last().copied().unwrap_or(f64::NAN),
        h.costs.last().copied().unwrap_or(f64::NAN) - tip_cost,
        band.map(|b| 1e3 * b)
    );
    println!(
        "K {} lambda {} {:?} stop {} iterations {} runs {} wall {wall:.2} s: max {:.3} mm, after 0.5 s {:.3} mm, rms {:.3} mm, max|w| {:.1} mm, refined diff {:.3} mm",
        settings.substeps,
        settings.lambda,
        settings.regularization,
        h.stop.name(),
        h.iterations,
        h.rollouts,
        1e3 * e.iter().copied().fold(0.0, f64::max),
        1e3 * after,
        1e3 * rms,
        1e3 * w,
        1e3 * h.refined_difference.unwrap_or(f64::NAN)
    );
}
