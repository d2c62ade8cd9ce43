//! Mesh convergence of the moving hub: the tip of an RP robot under prescribed motion with hub
//! crossings (link 2 of 1 m, EI = 2 N·m², m2 = 0.5 kg/m, payload 0.1 kg, d2 between 0.2 and
//! 0.6 m, 400 steps of 10 ms at 16 fixed substeps), at n elements against n = 64, for the
//! paper's node clamp and the hub-aligned link 2. Error: max |w_tip − w_tip(64)| over the rows,
//! in % of the n = 64 run's peak |w_tip|.
//!
//! `cargo run --release --example hub_mesh_study [N...]` (default 4 8 16 32)

use flexlink::expr::Expr;
use flexlink::integrate::Method;
use flexlink::kinematics::Geometry;
use flexlink::model::Model;
use flexlink::robot::Configuration;
use flexlink::simulate::{Grid, JointDrive, Outcome, Simulation};

fn run(m: &Model) -> Outcome {
    let drive = JointDrive::Motion([
        Expr::parse("0.5*sin(t)").unwrap(),
        Expr::parse("0.4 + 0.2*sin(2*t)").unwrap(),
    ]);
    let mut st = Method::GeneralizedAlpha { rho_inf: 0.9 }.stepper();
    let grid = Grid {
        duration: 4.0,
        steps: 400,
        substeps: 16,
        before: 0,
        after: 0,
        control: None,
    };
    let o = Simulation::new(m, &drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {});
    assert!(o.failure.is_none(), "{:?}", o.failure);
    o
}

fn main() {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ns = if ns.is_empty() {
        vec![4, 8, 16, 32]
    } else {
        ns
    };
    let g = Geometry {
        configuration: Configuration::RP,
        l1: 0.2,
        l2: 1.0,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let model = |n: usize, aligned: bool| {
        let m = Model::new(g.clone(), n, 0.2, 0.5, 2.0, Some(0.1), None, None);
        if aligned { m.with_hub_aligned() } else { m }
    };
    println!("| hub | n | max tip error, % of peak | events |");
    println!("|---|---|---|---|");
    for aligned in [false, true] {
        let reference = run(&model(64, aligned));
        let peak = reference
            .rows
            .iter()
            .map(|r| r.w_tip.abs())
            .fold(0.0, f64::max);
        for &n in &ns {
            let o = run(&model(n, aligned));
            let e = o
                .rows
                .iter()
                .zip(&reference.rows)
                .map(|(a, b)| (a.w_tip - b.w_tip).abs())
                .fold(0.0, f64::max);
            println!(
                "| {} | {n} | {:.3e} | {} |",
                if aligned { "aligned" } else { "nodes" },
                100.0 * e / peak,
                o.events.len()
            );
        }
    }
}
