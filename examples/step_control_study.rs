//! Error against cost of generalized-α's step control (docs/integration-step.md):
//! `cargo run --release --example step_control_study -- SCENE…` runs each scene's default
//! forward run (its `[drive]`, else the rigid feed-forward of its trajectory) with the explicit
//! Dormand–Prince 5(4) at rtol 1e-10 as the reference, then with generalized-α at each
//! `solver.rtol` of `RTOLS` (comma-separated, default 1e-2,3e-3,1e-3,3e-4,1e-4) and at the
//! fixed substeps of `SUBSTEPS` (comma-separated, default none), and prints one Markdown row
//! per run: the largest tip-deflection difference from the reference relative to the
//! reference's peak |w_tip|, for a prescribed motion the largest joint-force differences
//! relative to each force's peak, the integrator steps, Newton iterations and the wall time.
use flexlink::integrate::Method;
use flexlink::integrate::control::Control;
use flexlink::integrate::explicit::Pair;
use flexlink::model::Model;
use flexlink::run;
use flexlink::scene::Scene;
use flexlink::simulate::{JointDrive, Outcome};

fn list(name: &str, default: &str) -> Vec<f64> {
    std::env::var(name)
        .unwrap_or_else(|_| default.to_string())
        .split(',')
        .filter(|x| !x.is_empty())
        .map(|x| x.trim().parse().expect("a number"))
        .collect()
}

/// (tip error / peak, [f1, f2] error / peak) of `o` against `r`.
fn errors(o: &Outcome, r: &Outcome) -> (f64, [f64; 2]) {
    let peak = r.rows.iter().map(|x| x.w_tip.abs()).fold(0.0, f64::max);
    let tip = o
        .rows
        .iter()
        .zip(&r.rows)
        .map(|(a, b)| (a.w_tip - b.w_tip).abs())
        .fold(0.0, f64::max);
    let f = [0, 1].map(|k| {
        let p = r.rows.iter().map(|x| x.f[k].abs()).fold(0.0, f64::max);
        let d = o
            .rows
            .iter()
            .zip(&r.rows)
            .map(|(a, b)| (a.f[k] - b.f[k]).abs())
            .fold(0.0, f64::max);
        if p > 0.0 { d / p } else { 0.0 }
    });
    (tip / peak.max(f64::MIN_POSITIVE), f)
}

fn main() {
    let rtols = list("RTOLS", "1e-2,3e-3,1e-3,3e-4,1e-4");
    let fixed = list("SUBSTEPS", "");
    println!(
        "| scene | setting | tip error / peak | f1, f2 error / peak | steps | Newton iterations | wall s |"
    );
    println!("|---|---|---|---|---|---|---|");
    for path in std::env::args().skip(1) {
        let s = Scene::from_file(std::path::Path::new(&path)).expect("scene");
        let m = Model::from_robot(&s.robot).expect("model");
        let sv = s.solver.as_ref().expect("[solver]");
        let drive = run::forward_drive(&s, &m).expect("drive");
        let prescribed = matches!(drive, JointDrive::Motion(_));
        let reference = Method::Explicit {
            pair: Pair::Dopri5,
            rtol: 1e-10,
            atol: 1e-12,
        };
        let (r, wr) = run::forward(&s, &m, &drive, reference, sv.steps, 1).expect("reference");
        assert!(r.failure.is_none(), "{path}: reference {:?}", r.failure);
        let peak = r.rows.iter().map(|x| x.w_tip.abs()).fold(0.0, f64::max);
        println!(
            "| {path} | dopri5 rtol 1e-10 (peak w_tip {peak:.3e} m) | — | — | {} | — | {wr:.2} |",
            r.counters.steps
        );
        let ga = Method::GeneralizedAlpha {
            rho_inf: sv.integration.rho_inf,
        };
        let mut settings: Vec<(String, Option<Control>, usize)> = rtols
            .iter()
            .map(|&rtol| (format!("rtol {rtol:e}"), Some(Control { rtol }), 1))
            .collect();
        settings.extend(
            fixed
                .iter()
                .map(|&k| (format!("{k} substeps"), None, k as usize)),
        );
        for (name, control, k) in settings {
            let (o, w) = run::forward_stepping(&s, &m, &drive, ga, sv.steps, k, control)
                .expect("forward run");
            let (tip, f) = errors(&o, &r);
            let stop = o
                .failure
                .as_ref()
                .map_or(String::new(), |e| format!(" (stopped: {e})"));
            let forces = if prescribed {
                format!("{:.2} %, {:.2} %", 100.0 * f[0], 100.0 * f[1])
            } else {
                "—".to_string()
            };
            println!(
                "| {path} | {name}{stop} | {:.3} % | {forces} | {} | {} | {w:.2} |",
                100.0 * tip,
                o.counters.steps,
                o.counters.iterations
            );
            for warning in &o.warnings {
                eprintln!("{path} {name}: {warning}");
            }
        }
    }
}
