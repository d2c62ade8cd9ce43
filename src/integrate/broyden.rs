//! Broyden's ("good") method on top of a cached Newton matrix: the corrections of a step turned
//! into a secant method ([`Secant`]).

use nalgebra::DVector;

/// Broyden's ("good") method on top of the cached matrix S₀, in the form that stores only the
/// corrections s_0 … s_m of the step (Kelley 1995, *Iterative Methods for Linear and Nonlinear
/// Equations*, §7.3, algorithm `brsol`): the rank-one updates
/// H_{k+1} = H_k + (s_k − H_k·y_k)(s_kᵀH_k)/(s_kᵀH_k·y_k) of H ≈ S⁻¹, y_k the change of the
/// residual over s_k, applied to the modified-Newton correction p = −S₀⁻¹·r as
///
/// z = p + Σ_{j<m} s_{j+1}·(s_jᵀz)/|s_j|²,  s_{m+1} = z / (1 − s_mᵀz/|s_m|²).
///
/// Each iteration costs a few vector operations more than modified Newton, no matrix work, and
/// the secant condition H·y = s makes the iteration superlinear.
#[derive(Default)]
pub(super) struct Secant {
    /// (s_j, |s_j|²), j = 0 … m; only the first `len` are in use.
    steps: Vec<(DVector<f64>, f64)>,
    len: usize,
    /// Scratch: the modified-Newton correction.
    plain: DVector<f64>,
}

impl Secant {
    /// Forgets the recorded corrections (a new step, or a fresh matrix).
    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    /// Whether no correction is recorded (Broyden's updates have not begun).
    pub(super) fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Turns the modified-Newton correction `p` (in place) into Broyden's, and records it.
    pub(super) fn correct(&mut self, p: &mut DVector<f64>) {
        let m = self.len;
        self.plain.clone_from(p);
        if m > 0 {
            for j in 0..m - 1 {
                let (sj, nj) = &self.steps[j];
                let c = sj.dot(p) / nj;
                p.axpy(c, &self.steps[j + 1].0, 1.0);
            }
            let (sm, nm) = &self.steps[m - 1];
            let denom = 1.0 - sm.dot(p) / nm;
            if denom.is_finite() && denom.abs() > 1e-8 {
                *p /= denom;
            } else {
                // a degenerate update: restart from the plain correction
                p.copy_from(&self.plain);
                self.len = 0;
            }
        }
        let norm = p.norm_squared();
        if !(norm > 0.0 && norm.is_finite()) {
            self.len = 0;
            return;
        }
        if self.len == self.steps.len() {
            self.steps.push((p.clone(), norm));
        } else {
            let slot = &mut self.steps[self.len];
            slot.0.clone_from(p);
            slot.1 = norm;
        }
        self.len += 1;
    }
}

#[cfg(test)]
mod tests {
    use crate::integrate::broyden::Secant;
    use nalgebra::{DMatrix, DVector};

    /// Iterations x ← x + s of `correct`ed corrections on A·x = b from H₀ ≈ A⁻¹ until
    /// |s|∞ ≤ 1e-13; `None` after 200.
    fn iterations(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        h0: &DMatrix<f64>,
        broyden: bool,
    ) -> Option<usize> {
        let mut x = DVector::zeros(b.len());
        let mut secant = Secant::default();
        for k in 1..=200 {
            let r = a * &x - b;
            let mut s = -(h0 * r);
            if broyden {
                secant.correct(&mut s);
            }
            x += &s;
            if s.amax() <= 1e-13 {
                let exact = a.clone().lu().solve(b).unwrap();
                assert!((x - exact).amax() < 1e-11);
                return Some(k);
            }
        }
        None
    }

    /// Broyden's good method solves a linear system of dimension n in at most 2n iterations
    /// (Gay 1979), whatever the (nonsingular) starting matrix; modified Newton with the same
    /// H₀ contracts only by the spectral radius of I − H₀A.
    #[test]
    fn broyden_terminates_on_linear_systems_where_modified_newton_crawls() {
        let n = 5;
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                4.0 + i as f64
            } else {
                1.0 / (1.0 + (i + 2 * j) as f64)
            }
        });
        let b = DVector::from_fn(n, |i, _| (i as f64 + 1.0).sin());
        // H₀: the inverse of A with its diagonal 2.5 times too large
        let mut stale = a.clone();
        for i in 0..n {
            stale[(i, i)] *= 2.5;
        }
        let h0 = stale.try_inverse().unwrap();
        let broyden = iterations(&a, &b, &h0, true).expect("Broyden converges");
        // (+1: the iteration that finds the correction below the tolerance)
        assert!(broyden <= 2 * n + 1, "{broyden} iterations");
        let plain = iterations(&a, &b, &h0, false).expect("modified Newton converges");
        assert!(
            plain > 3 * broyden,
            "modified Newton {plain} vs Broyden {broyden}"
        );
    }
}
