//! `modes` against the analytic Euler–Bernoulli clamped–free beam with a tip mass.
//!
//! Frequency equation (e.g. Blevins, *Formulas for natural frequency and mode shape*, table 8-1;
//! Laura et al. 1974): 1 + cos βL·cosh βL + (mt/(m2 L))·βL·(cos βL·sinh βL − sin βL·cosh βL) = 0,
//! ω = β²·√(EI/m2). Roots by bisection on sign changes of a fine scan in βL, here, independently
//! of the finite-element code.

#![allow(clippy::needless_range_loop)] // index loops read as the formulas do

use flexlink::kinematics::Geometry;
use flexlink::model::Model;
use flexlink::modes::natural_frequencies;
use flexlink::robot::Configuration;

/// The first `k` roots βL of the clamped–free frequency equation with mass ratio `r` = mt/(m2 L).
fn analytic_beta_l(r: f64, k: usize) -> Vec<f64> {
    let f = |x: f64| 1.0 + x.cos() * x.cosh() + r * x * (x.cos() * x.sinh() - x.sin() * x.cosh());
    // Divide by cosh to keep the function O(1) for large βL.
    let g = |x: f64| f(x) / x.cosh();
    let mut roots = vec![];
    let mut a = 1e-3;
    let step = 1e-3;
    while roots.len() < k {
        let b = a + step;
        if g(a) * g(b) < 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(lo) * g(mid) <= 0.0 {
                    hi = mid
                } else {
                    lo = mid
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        a = b;
    }
    roots
}

fn cantilever(
    config: Configuration,
    n: usize,
    l2: f64,
    m2: f64,
    ei: f64,
    mt: Option<f64>,
) -> Model {
    let geometry = Geometry {
        configuration: config,
        l1: 0.2,
        l2,
        alpha0: 0.3,
        beta0: 0.4,
    };
    Model::new(geometry, n, 0.157, m2, ei, mt, None, None)
}

#[test]
fn textbook_roots_without_tip_mass() {
    // Classic clamped–free values βL = 1.8751, 4.6941, 7.8548 (Blevins).
    let r = analytic_beta_l(0.0, 3);
    for (got, want) in r.iter().zip([1.875104, 4.694091, 7.854757]) {
        assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    }
}

/// The paper's link 2 (Table 2) with its payload: first three frequencies within 0.1 % at n = 20,
/// and every one of them decreasing towards the analytic value as n grows (consistent mass:
/// Rayleigh–Ritz upper bounds).
#[test]
fn converges_from_above_to_analytic_with_tip_mass() {
    let (l2, m2, ei, mt) = (0.8, 0.0785, 2e10 * 2e-13, 0.020);
    let exact: Vec<f64> = analytic_beta_l(mt / (m2 * l2), 3)
        .iter()
        .map(|bl| (bl / l2).powi(2) * (ei / m2).sqrt())
        .collect();
    for config in [Configuration::PR, Configuration::RR] {
        let mut previous = vec![f64::INFINITY; 3];
        for n in [3, 5, 10, 20, 40] {
            let w = natural_frequencies(&cantilever(config, n, l2, m2, ei, Some(mt)), 0.1, 0.7)
                .unwrap();
            for i in 0..3 {
                assert!(
                    w[i] >= exact[i] * (1.0 - 1e-12),
                    "n={n} mode {i}: {} below exact {}",
                    w[i],
                    exact[i]
                );
                assert!(
                    w[i] <= previous[i] * (1.0 + 1e-12),
                    "n={n} mode {i} did not decrease"
                );
                if n >= 20 {
                    let rel = (w[i] - exact[i]) / exact[i];
                    assert!(rel < 1e-3, "n={n} mode {i}: rel err {rel}");
                }
            }
            previous = w[..3].to_vec();
        }
    }
}

/// A P joint 2 with d2 a multiple of le: the free part is a cantilever of length d2 clamped at
/// the last node inside the hub (SPEC §1), heavy tip mass (mt = 2·m2·d2).
#[test]
fn sliding_link_is_cantilever_of_free_length() {
    let (l2, m2, ei) = (1.0, 0.5, 30.0);
    let n = 40;
    for config in [Configuration::RP, Configuration::PP] {
        for free in [10usize, 25, 40] {
            let d2 = free as f64 * l2 / n as f64;
            let mt = 2.0 * m2 * d2;
            let w =
                natural_frequencies(&cantilever(config, n, l2, m2, ei, Some(mt)), 0.3, d2).unwrap();
            assert_eq!(w.len(), 2 * free, "free elastic coordinates");
            let bl = analytic_beta_l(mt / (m2 * d2), 2);
            for i in 0..2 {
                let exact = (bl[i] / d2).powi(2) * (ei / m2).sqrt();
                let rel = (w[i] - exact) / exact;
                assert!(
                    (0.0..2e-3).contains(&(rel + 1e-12)),
                    "{config:?} d2={d2} mode {i}: rel {rel}"
                );
            }
        }
    }
}

#[test]
fn rigid_robot_and_fully_retracted_link_have_no_modes() {
    assert!(
        natural_frequencies(
            &cantilever(Configuration::RR, 0, 0.8, 0.1, 1.0, None),
            0.0,
            0.0
        )
        .unwrap()
        .is_empty()
    );
    assert!(
        natural_frequencies(
            &cantilever(Configuration::RP, 5, 0.8, 0.1, 1.0, None),
            0.0,
            0.0
        )
        .unwrap()
        .is_empty()
    );
}

/// The hub-aligned link 2 (`link2.hub = "aligned"`) is a cantilever of exactly the free length
/// d2 with the payload, wherever the hub is: C_RP's link 2 (Table 2, n = 5) at hub positions
/// between the paper's nodes (le = 0.16 m), first frequency within 1e-3 of the analytic value
/// (from above: consistent mass gives Rayleigh–Ritz upper bounds), the second within 1e-2. The
/// paper's node clamp at the same d2 sits up to one element behind the hub and is off by up to
/// −46 % (d2 = 0.33 m: 1.936 rad/s, the value at d2 = 0.48 m, against 3.574 rad/s).
#[test]
fn hub_aligned_link_is_cantilever_of_free_length_between_nodes() {
    let (l2, m2, ei, mt) = (0.8, 0.0785, 2e10 * 2e-13, 0.020);
    for config in [Configuration::RP, Configuration::PP] {
        let nodes = cantilever(config, 5, l2, m2, ei, Some(mt));
        let aligned = nodes.clone().with_hub_aligned();
        for d2 in [0.05, 0.13, 0.33, 0.47, 0.71, 0.8] {
            let w = natural_frequencies(&aligned, 0.3, d2).unwrap();
            assert_eq!(
                w.len(),
                10,
                "n = 5: ten free elastic coordinates at every d2"
            );
            let bl = analytic_beta_l(mt / (m2 * d2), 2);
            for (i, tol) in [(0, 1e-3), (1, 1e-2)] {
                let exact = (bl[i] / d2).powi(2) * (ei / m2).sqrt();
                let rel = (w[i] - exact) / exact;
                assert!(
                    (0.0..tol).contains(&(rel + 1e-12)),
                    "{config:?} d2={d2} mode {i}: {} vs {exact}, rel {rel:e}",
                    w[i]
                );
            }
        }
        let exact = (analytic_beta_l(mt / (m2 * 0.33), 1)[0] / 0.33).powi(2) * (ei / m2).sqrt();
        let paper = natural_frequencies(&nodes, 0.3, 0.33).unwrap()[0];
        assert!((exact - 3.574).abs() < 1e-3, "{exact}");
        assert!((paper - 1.936).abs() < 1e-3, "{paper}");
    }
}

/// Below the shortest free length d_min = 0.01·L2 the hub-aligned link 2 is rigid (no modes);
/// just above it, the cantilever of length d2 (its stiffness grows like 1/d2³, still finite).
#[test]
fn hub_aligned_link_near_zero_free_length() {
    let (l2, m2, ei, mt) = (0.8, 0.0785, 2e10 * 2e-13, 0.020);
    let m = cantilever(Configuration::RP, 5, l2, m2, ei, Some(mt)).with_hub_aligned();
    let d_min = m.min_free_length().unwrap();
    assert!((d_min - 0.008).abs() < 1e-15);
    for d2 in [0.0, 0.5 * d_min, d_min] {
        assert!(
            natural_frequencies(&m, 0.0, d2).unwrap().is_empty(),
            "d2 = {d2}"
        );
    }
    let d2 = 1.5 * d_min;
    let w = natural_frequencies(&m, 0.0, d2).unwrap();
    let exact = (analytic_beta_l(mt / (m2 * d2), 1)[0] / d2).powi(2) * (ei / m2).sqrt();
    assert!(((w[0] - exact) / exact).abs() < 1e-3, "{} vs {exact}", w[0]);
}
