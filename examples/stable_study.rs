//! The stable inverse on a scene (docs/stable.md):
//! `cargo run --release --example stable_study -- SCENE [K [LAMBDA [PRE POST]]]` (`TOL=…` the
//! stall tolerance, default `stable::TOLERANCE`; `WPRE=…` the tip's weight before 0) prints each
//! accepted cost with its wall time, the windows and zeros, then the method that answered, the
//! tip error on [0, T] and in the windows, the self-check and the cost in replays.
use flexlink::inverse::stable::{DEFAULT_LAMBDA, DEFAULT_MAX_ITERATIONS, Settings, solve};
use flexlink::model::Model;
use flexlink::scene::Scene;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let s = Scene::from_file(std::path::Path::new(&a[1])).expect("scene");
    let m = Model::from_robot(&s.robot).expect("model");
    let sv = s.solver.as_ref().expect("[solver]");
    let traj = s.trajectory.as_ref().expect("[trajectory]");
    let settings = Settings {
        duration: sv.duration,
        steps: sv.steps,
        branch: s.robot.joints.branch,
        substeps: a.get(2).map_or(
            flexlink::inverse::stable::default_substeps(1, sv.duration / sv.steps as f64),
            |k| k.parse().expect("K"),
        ),
        rho_inf: sv.integration.rho_inf,
        lambda: a
            .get(3)
            .map_or(DEFAULT_LAMBDA, |l| l.parse().expect("LAMBDA")),
        max_iterations: DEFAULT_MAX_ITERATIONS,
        pre_actuation: a.get(4).map(|p| p.parse().expect("PRE")),
        post_actuation: a.get(5).map(|p| p.parse().expect("POST")),
        window_weights: [
            std::env::var("WPRE").map_or(flexlink::inverse::stable::WINDOW_WEIGHTS[0], |v| {
                v.parse().expect("WPRE")
            }),
            flexlink::inverse::stable::WINDOW_WEIGHTS[1],
        ],
        tolerance: std::env::var("TOL").map_or(flexlink::inverse::stable::TOLERANCE, |v| {
            v.parse().expect("TOL")
        }),
    };
    let t0 = std::time::Instant::now();
    let o = solve(&m, traj, settings, &mut |k, c| {
        eprintln!("{k:3} {c:.6e} {:.3} s", t0.elapsed().as_secs_f64())
    })
    .expect("windows");
    let wall = t0.elapsed().as_secs_f64();
    let h = &o.horizon;
    let rows = &h.inverse.rows;
    let inside = |t: f64| (-1e-9..=sv.duration + 1e-9).contains(&t);
    let max_in = rows
        .iter()
        .filter(|r| inside(r.t))
        .map(|r| r.tip_error)
        .fold(0.0, f64::max);
    let max_out = rows
        .iter()
        .filter(|r| !inside(r.t))
        .map(|r| r.tip_error)
        .fold(0.0, f64::max);
    let w = rows.iter().map(|r| r.w_tip.abs()).fold(0.0, f64::max);
    println!(
        "windows {:?} pre {:.3} post {:.3} (used {:?}) rates {:?}",
        o.windows.sizing, o.windows.pre, o.windows.post, o.actuation, o.windows.unstable_rates
    );
    println!(
        "method {} stop {} iterations {} rollouts {} wall {wall:.2} s replays {:.1}: max tip error [0,T] {:.4} mm, windows {:.3} mm, max|w| {:.1} mm, self-check {:.4} mm, failure {:?}",
        o.method.name(),
        h.stop.name(),
        h.iterations,
        h.rollouts,
        o.replays,
        1e3 * max_in,
        1e3 * max_out,
        1e3 * w,
        h.refined_difference.map_or(f64::NAN, |d| 1e3 * d),
        h.inverse.failure
    );
}
