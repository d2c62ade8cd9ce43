//! The state of the integration at one time: Q, Q̇, Q̈ and generalized-α's a.

/// The state at one time: Q, Q̇, Q̈ and the generalized-α acceleration-like variable a.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// t \[s\].
    pub t: f64,
    /// Q.
    pub q: Vec<f64>,
    /// Q̇.
    pub v: Vec<f64>,
    /// Q̈.
    pub acc: Vec<f64>,
    /// a (generalized-α history; equal to Q̈ after a restart).
    pub a: Vec<f64>,
}

impl State {
    /// The state at rest at zero, t = 0, for `n` coordinates.
    pub fn zeros(n: usize) -> State {
        State {
            t: 0.0,
            q: vec![0.0; n],
            v: vec![0.0; n],
            acc: vec![0.0; n],
            a: vec![0.0; n],
        }
    }

    /// Sets the non-free coordinates from `fixed` values (index, q, q̇, q̈); their a = q̈.
    pub fn apply_fixed(&mut self, fixed: &[(usize, f64, f64, f64)]) {
        for &(i, q, v, a) in fixed {
            self.q[i] = q;
            self.v[i] = v;
            self.acc[i] = a;
            self.a[i] = a;
        }
    }
}
