//! The factored Newton matrix of the implicit integrator on its free coordinates, solved in
//! O(n) when it is an arrowhead.
//!
//! S = ∂r/∂Q̈ + γ′·∂r/∂Q̇ + β′·∂r/∂Q of the linear beam in its floating frame has M's pattern
//! (`model::mass::for_each_in_pattern`): the joint rows and columns, and the band |i − k| ≤ 3
//! of the elastic block (each element couples its own six coordinates). On the free
//! coordinates, ordered joints first (b ≤ 2 of them) then the elastic ones (m, contiguous),
//!
//! S_ff = [A B; C E],  A: b × b, B: b × m, C: m × b, E: m × m banded (p = 3 sub- and
//! super-diagonals),
//!
//! is factored by a banded LU of E with partial pivoting (LAPACK's `gbtrf` scheme: the row
//! interchanges stay inside the band and widen U's upper band to 2p) and the Schur complement
//! A′ = A − B·E⁻¹·C (b × b, LU with partial pivoting); a solve is
//!
//! y = E⁻¹·r_e,  x_b = A′⁻¹·(r_b − B·y),  x_e = y − (E⁻¹C)·x_b.
//!
//! Factor and solve cost O(n·p²) and O(n·p) instead of the dense LU's O(n³) and O(n²); up to
//! [`DENSE_UP_TO`] free coordinates the dense LU is the faster one and is used.
//! Any other pattern (the dense M of geometric stiffening, which the caller names; a free set
//! whose elastic part is not contiguous), or a pivot of E that vanishes, takes nalgebra's dense
//! LU of S_ff instead. Both
//! solve the same system; they agree to rounding (tests in this module).

use nalgebra::{DMatrix, DVector, LU};

/// Half-bandwidth of the elastic block: an element couples coordinates 2j … 2j+3.
pub const BAND: usize = 3;

/// Up to this many free coordinates the dense LU is used even for an arrowhead: its solve is
/// vectorized over short dense rows, and on C_PR with n = 5 (12 free coordinates) it takes
/// about 1.4 k instructions against the banded solve's 2.0 k (callgrind); the banded
/// factorization wins from a few elements more on, and by far at n = 80.
pub const DENSE_UP_TO: usize = 16;

/// S_ff factored, as an arrowhead or densely.
#[derive(Clone, Debug)]
pub enum NewtonFactor {
    /// The bordered banded factorization.
    Arrowhead(Arrowhead),
    /// nalgebra's LU with partial pivoting of S_ff.
    Dense(LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
}

impl NewtonFactor {
    /// S restricted to the rows and columns `free` (ascending indices into `full`'s
    /// 2n+4 coordinates), factored; `banded`: whether S has M's banded pattern (no geometric
    /// stiffening), else the dense LU, which is also used up to [`DENSE_UP_TO`] coordinates.
    pub fn new(full: &DMatrix<f64>, free: &[usize], banded: bool) -> NewtonFactor {
        let arrow = banded && free.len() > DENSE_UP_TO;
        match arrow.then(|| Arrowhead::new(full, free)).flatten() {
            Some(a) => NewtonFactor::Arrowhead(a),
            None => NewtonFactor::Dense(
                DMatrix::from_fn(free.len(), free.len(), |r, c| full[(free[r], free[c])]).lu(),
            ),
        }
    }

    /// Overwrites `x` (ordered as `free`) with S_ff⁻¹·x; false if S_ff is singular.
    pub fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        match self {
            NewtonFactor::Arrowhead(a) => a.solve_mut(x),
            NewtonFactor::Dense(lu) => lu.solve_mut(x),
        }
    }
}

/// The bordered banded factorization of S_ff (see the module docs).
#[derive(Clone, Debug)]
pub struct Arrowhead {
    /// b: joint coordinates in the free set (0, 1 or 2), first in its order.
    b: usize,
    /// m: elastic coordinates in the free set.
    m: usize,
    /// E's LU, row i holding columns i − p … i + 2p (`WIDTH` entries, U's part after the
    /// elimination).
    band: Vec<f64>,
    /// The multipliers of column k, rows k+1 … k+p.
    lower: Vec<f64>,
    /// Row interchanged with row k at step k.
    pivots: Vec<usize>,
    /// B (b × m, row-major).
    border_rows: Vec<f64>,
    /// E⁻¹·C (m × b, column-major).
    e_inv_c: Vec<f64>,
    /// A′ = A − B·E⁻¹·C factored: its entries (row-major, b × b) after elimination with the
    /// row interchange `schur_swap` (b = 2) and the multiplier in entry (1, 0).
    schur: [f64; 4],
    schur_swap: bool,
}

/// Stored entries per row of E's band: p below, the diagonal, 2p above.
const WIDTH: usize = 3 * BAND + 1;

impl Arrowhead {
    /// The factorization, or `None` if the elastic coordinates of `free` are not contiguous or
    /// E has a zero pivot. `full` must have the arrowhead pattern (entries of the elastic block
    /// more than [`BAND`] off the diagonal are ignored).
    pub fn new(full: &DMatrix<f64>, free: &[usize]) -> Option<Arrowhead> {
        let b = free.iter().take_while(|&&i| i < 2).count();
        let elastic = &free[b..];
        let m = elastic.len();
        if elastic.windows(2).any(|w| w[1] != w[0] + 1)
            || free[..b].windows(2).any(|w| w[1] <= w[0])
        {
            return None;
        }
        let e0 = elastic.first().copied().unwrap_or(0);
        let (band, lower, pivots) = band_lu(full, e0, m)?;
        let mut a = Arrowhead {
            b,
            m,
            band,
            lower,
            pivots,
            border_rows: vec![0.0; b * m],
            e_inv_c: vec![0.0; m * b],
            schur: [0.0; 4],
            schur_swap: false,
        };
        for r in 0..b {
            for c in 0..m {
                a.border_rows[r * m + c] = full[(free[r], e0 + c)];
            }
        }
        a.factor_schur(full, free, e0)?;
        Some(a)
    }

    /// E⁻¹·C into `e_inv_c` and the Schur complement A′ = A − B·E⁻¹·C, factored (LU with
    /// partial pivoting), into `schur`; `None` at a zero pivot of A′. `e0`: the first elastic
    /// coordinate of the free set.
    fn factor_schur(&mut self, full: &DMatrix<f64>, free: &[usize], e0: usize) -> Option<()> {
        let (b, m) = (self.b, self.m);
        let mut col = vec![0.0; m];
        let mut schur = [0.0; 4];
        for c in 0..b {
            for (i, x) in col.iter_mut().enumerate() {
                *x = full[(e0 + i, free[c])];
            }
            self.band_solve(&mut col);
            self.e_inv_c[c * m..(c + 1) * m].copy_from_slice(&col);
            for r in 0..b {
                let mut s = full[(free[r], free[c])];
                for (k, y) in col.iter().enumerate() {
                    s -= self.border_rows[r * m + k] * y;
                }
                schur[r * 2 + c] = s;
            }
        }
        if b == 2 && schur[2].abs() > schur[0].abs() {
            schur.swap(0, 2);
            schur.swap(1, 3);
            self.schur_swap = true;
        }
        if b >= 1 && (schur[0] == 0.0 || !schur[0].is_finite()) {
            return None;
        }
        if b == 2 {
            let f = schur[2] / schur[0];
            schur[2] = f;
            schur[3] -= f * schur[1];
            if schur[3] == 0.0 || !schur[3].is_finite() {
                return None;
            }
        }
        self.schur = schur;
        Some(())
    }

    /// y ← E⁻¹·y (length m).
    fn band_solve(&self, y: &mut [f64]) {
        let m = self.m;
        if m == 0 {
            return;
        }
        // L: the interchanges and multipliers in the order of the elimination
        for k in 0..m {
            let p = self.pivots[k];
            if p != k {
                y.swap(k, p);
            }
            let yk = y[k];
            let below = &mut y[k + 1..(k + BAND + 1).min(m)];
            let l = &self.lower[k * BAND..k * BAND + below.len()];
            for (yi, li) in below.iter_mut().zip(l) {
                *yi -= li * yk;
            }
        }
        // U: row k holds columns k − p … k + 2p, the diagonal at offset p
        for k in (0..m).rev() {
            let row = &self.band[k * WIDTH..(k + 1) * WIDTH];
            let right = &y[k + 1..(k + 2 * BAND + 1).min(m)];
            let mut s = y[k];
            for (u, yc) in row[BAND + 1..].iter().zip(right) {
                s -= u * yc;
            }
            y[k] = s / row[BAND];
        }
    }

    /// Overwrites `x` (ordered as the free set) with S_ff⁻¹·x. True: the factorization has no
    /// zero pivot (as nalgebra's `LU::solve_mut`, a solve whose input is not finite is not
    /// an error here; the integrator checks its iterates).
    pub fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        let (b, m) = (self.b, self.m);
        let (xb, xe) = x.as_mut_slice().split_at_mut(b);
        self.band_solve(xe);
        // r_b − B·y
        let mut rb = [0.0; 2];
        for r in 0..b {
            let row = &self.border_rows[r * m..(r + 1) * m];
            rb[r] = xb[r] - row.iter().zip(xe.iter()).map(|(a, y)| a * y).sum::<f64>();
        }
        // A′⁻¹
        let s = &self.schur;
        let sol = match b {
            0 => [0.0; 2],
            1 => [rb[0] / s[0], 0.0],
            _ => {
                if self.schur_swap {
                    rb.swap(0, 1);
                }
                let z1 = rb[1] - s[2] * rb[0];
                let x1 = z1 / s[3];
                [(rb[0] - s[1] * x1) / s[0], x1]
            }
        };
        xb[..b].copy_from_slice(&sol[..b]);
        for c in 0..b {
            let col = &self.e_inv_c[c * m..(c + 1) * m];
            for (y, e) in xe.iter_mut().zip(col) {
                *y -= e * sol[c];
            }
        }
        true
    }
}

/// The banded LU with partial pivoting of the elastic block E (the m coordinates from `e0` of
/// `full`): (E's band after the elimination, the multipliers, the pivot rows) as [`Arrowhead`]
/// stores them; `None` at a zero pivot.
fn band_lu(full: &DMatrix<f64>, e0: usize, m: usize) -> Option<(Vec<f64>, Vec<f64>, Vec<usize>)> {
    let mut band = vec![0.0; m * WIDTH];
    let at = |i: usize, c: usize| i * WIDTH + (c + BAND - i);
    for i in 0..m {
        for c in i.saturating_sub(BAND)..(i + BAND + 1).min(m) {
            band[at(i, c)] = full[(e0 + i, e0 + c)];
        }
    }
    let mut lower = vec![0.0; m * BAND];
    let mut pivots = vec![0; m];
    for k in 0..m {
        let last = (k + BAND).min(m - 1);
        let mut p = k;
        for i in k + 1..=last {
            if band[at(i, k)].abs() > band[at(p, k)].abs() {
                p = i;
            }
        }
        let pivot = band[at(p, k)];
        if pivot == 0.0 || !pivot.is_finite() {
            return None;
        }
        pivots[k] = p;
        let right = (k + 2 * BAND).min(m - 1);
        if p != k {
            for c in k..=right {
                band.swap(at(k, c), at(p, c));
            }
        }
        for i in k + 1..=last {
            let f = band[at(i, k)] / band[at(k, k)];
            lower[k * BAND + (i - k - 1)] = f;
            band[at(i, k)] = 0.0;
            if f != 0.0 {
                for c in k + 1..=right {
                    band[at(i, c)] -= f * band[at(k, c)];
                }
            }
        }
    }
    Some((band, lower, pivots))
}

#[cfg(test)]
mod tests {
    use crate::integrate::arrowhead::{Arrowhead, BAND, NewtonFactor};
    use nalgebra::{DMatrix, DVector};

    /// A bound on the condition number of the test matrices (the weak diagonal's 1e-3 against
    /// entries of order 1, and the pivoting it forces): the two solves differ by up to
    /// CONDITION·n·ε relative.
    const CONDITION: f64 = 1e4;

    /// A matrix with the Newton matrix's pattern on n = 2k + 4 coordinates, nonsymmetric, and
    /// (with `weak`) a tiny diagonal in E so that the band LU must pivot.
    fn arrowhead(n: usize, weak: bool) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, k| {
            let joint = i < 2 || k < 2;
            if !joint && i.abs_diff(k) > BAND {
                return 0.0;
            }
            let v = ((3 * i + 7 * k) as f64).sin() + 0.3 * (i as f64 - k as f64);
            if i == k {
                if weak && i >= 2 { 1e-3 * v } else { 6.0 + v }
            } else {
                v
            }
        })
    }

    /// The arrowhead solve equals the dense LU's to rounding on every free set the integrator
    /// makes (joints free or prescribed, clamped nodes at the root), with and without pivoting.
    #[test]
    fn equals_dense_lu() {
        for n in [4usize, 6, 14, 30, 60] {
            for weak in [false, true] {
                let full = arrowhead(n, weak);
                for (joints, clamped) in [(true, 1), (false, 1), (true, 0), (false, 2)] {
                    let mut free: Vec<usize> = if joints { vec![0, 1] } else { vec![] };
                    free.extend((2 + 2 * clamped).min(n)..n);
                    if free.is_empty() {
                        continue;
                    }
                    let f = Arrowhead::new(&full, &free).expect("an arrowhead");
                    let s =
                        DMatrix::from_fn(free.len(), free.len(), |r, c| full[(free[r], free[c])]);
                    let rhs = DVector::from_fn(free.len(), |i, _| (i as f64 * 0.7).cos());
                    let mut x = rhs.clone();
                    assert!(f.solve_mut(&mut x));
                    let mut y = rhs.clone();
                    assert!(s.clone().lu().solve_mut(&mut y));
                    let scale = y.amax().max(1.0);
                    let tol = CONDITION * free.len() as f64 * f64::EPSILON * scale;
                    assert!(
                        (&x - &y).amax() <= tol,
                        "n = {n}, weak {weak}, {free:?}: {:e}",
                        (&x - &y).amax()
                    );
                    let residual = (&s * &x - &rhs).amax();
                    assert!(residual <= tol, "residual {residual:e}");
                }
            }
        }
    }

    /// A dense pattern (geometric stiffening) or a non-contiguous elastic part takes the dense
    /// LU; a large arrowhead the banded factorization.
    #[test]
    fn dense_pattern_falls_back() {
        let full = arrowhead(14, false);
        let free: Vec<usize> = (0..14).filter(|&i| i != 2 && i != 3).collect();
        assert!(matches!(
            NewtonFactor::new(&full, &free, false),
            NewtonFactor::Dense(_)
        ));
        let free: Vec<usize> = vec![0, 1, 4, 5, 8, 9];
        assert!(Arrowhead::new(&full, &free).is_none());
        let large = arrowhead(40, false);
        let free: Vec<usize> = (0..40).filter(|&i| i != 2 && i != 3).collect();
        assert!(matches!(
            NewtonFactor::new(&large, &free, true),
            NewtonFactor::Arrowhead(_)
        ));
    }
}
