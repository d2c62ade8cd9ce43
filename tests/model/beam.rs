//! `beam::stiffness` and `beam::quadrature`: the element stiffness against the textbook
//! Euler–Bernoulli matrix, and the exactness of the Gauss–Legendre rules.

use crate::common::*;

/// K equals the textbook Euler–Bernoulli element stiffness EI/le³ ×
/// [12, 6le, −12, 6le; 6le, 4le², −6le, 2le²; −12, −6le, 12, −6le; 6le, 2le², −6le, 4le²].
#[test]
fn stiffness_is_textbook() {
    for (ei, le) in [(4e3, 0.16), (1.0, 2.0), (7.5e6, 0.01)] {
        let k = flexlink::beam::stiffness::element_stiffness(ei, le);
        let c = ei / le.powi(3);
        let e = [
            [12.0, 6.0 * le, -12.0, 6.0 * le],
            [6.0 * le, 4.0 * le * le, -6.0 * le, 2.0 * le * le],
            [-12.0, -6.0 * le, 12.0, -6.0 * le],
            [6.0 * le, 2.0 * le * le, -6.0 * le, 4.0 * le * le],
        ];
        let want: Vec<f64> = (0..16).map(|i| c * e[i % 4][i / 4]).collect();
        assert!(rel_err(k.as_slice(), &want, 0.0) <= ROUNDING, "{k}");
    }
}

/// Gauss–Legendre rules integrate x^k exactly for k ≤ 2p − 1 and not for k = 2p.
#[test]
fn gauss_legendre_exactness() {
    use flexlink::beam::quadrature::gauss_legendre;
    for p in 1..=8 {
        let (x, w) = gauss_legendre(p);
        for k in 0..=2 * p {
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
            let exact = if k % 2 == 1 {
                0.0
            } else {
                2.0 / (k as f64 + 1.0)
            };
            if k < 2 * p {
                assert!(
                    (got - exact).abs() <= 1e-14,
                    "p={p} k={k}: {got} vs {exact}"
                );
            } else {
                assert!(
                    (got - exact).abs() > 1e-6,
                    "p={p} k={k} should not be exact"
                );
            }
        }
    }
}
