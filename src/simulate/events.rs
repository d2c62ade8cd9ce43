//! Hub events of a P joint 2: a node enters or leaves the hub at the time d2 crosses
//! L2 − k·le. A step that crosses a threshold ([`crossing`]) is shortened to end on it, the
//! step length found by the Illinois method ([`illinois`]) to within [`EVENT_TOLERANCE`] of L2.

use super::error::SimError;
use crate::model::Model;

/// Margin \[relative to L2\] by which d2 must pass a node's threshold before a release fires:
/// 1e-10·L2 keeps a node just captured at d2 ≈ L2 − k·le (located to 1e-12·L2) from being
/// released at once by rounding, and delays a release by no more than that distance.
pub const RELEASE_MARGIN: f64 = 1e-10;

/// Tolerance \[relative to L2\] on d2 at a located hub event.
pub const EVENT_TOLERANCE: f64 = 1e-12;

/// Iterations of the Illinois method at most in locating one hub event.
pub const MAX_EVENT_ITERATIONS: usize = 100;

/// A hub threshold crossed by a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The d2 \[m\] at which the event fires.
    pub target: f64,
    /// A capture (true) or a release.
    pub capture: bool,
    /// Clamped nodes after it.
    pub after: usize,
}

/// The hub event, if any, of a step that ends at time `t` \[s\] with d2 = `d2` \[m\] from a
/// clamp of `clamped` nodes; [`SimError::OutOfLink`] if it releases the last node.
pub fn crossing(
    model: &Model,
    clamped: usize,
    t: f64,
    d2: f64,
) -> Result<Option<Crossing>, SimError> {
    let (capture, release) = crate::boundary::thresholds(
        &model.geometry,
        model.elements,
        clamped,
        model.min_free_length(),
        RELEASE_MARGIN * model.geometry.l2,
    );
    match capture {
        Some(c) if d2 <= c.d2 => Ok(Some(Crossing {
            target: c.d2,
            capture: true,
            after: c.clamped,
        })),
        _ if d2 > release.d2 => {
            if release.clamped == 0 {
                return Err(SimError::OutOfLink { t, d2 });
            }
            Ok(Some(Crossing {
                target: release.d2,
                capture: false,
                after: release.clamped,
            }))
        }
        _ => Ok(None),
    }
}

/// When [`illinois`] stops: |g| ≤ `g`, or a bracket no wider than `x`, or after
/// `max_iterations` iterations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// On |g(x)|.
    pub g: f64,
    /// On the bracket's width.
    pub x: f64,
    /// The iteration cap.
    pub max_iterations: usize,
}

/// The last iterate of [`illinois`].
#[derive(Clone, Debug, PartialEq)]
pub struct Root<T> {
    /// x.
    pub x: f64,
    /// g(x).
    pub g: f64,
    /// What the function computed along with g(x).
    pub value: T,
    /// Iterations made.
    pub iterations: usize,
    /// Whether a tolerance was met (false: the iteration cap stopped it).
    pub converged: bool,
}

/// The Illinois method (modified regula falsi; Dowell & Jarratt 1971) for g(x) = 0 on the
/// bracket \[lo, hi\] with g(lo), g(hi) of opposite signs: each iterate is the secant point of
/// the bracket, kept 1e-3 of its width inside it; an end that is kept twice in a row has its g
/// halved (superlinear where regula falsi is linear). `g` returns g(x) and a value computed
/// with it; `at_hi` is the value at hi (returned if no iteration is made).
pub fn illinois<T, E>(
    mut g: impl FnMut(f64) -> Result<(f64, T), E>,
    (mut lo, mut glo): (f64, f64),
    (mut hi, mut ghi): (f64, f64),
    at_hi: T,
    tol: Tolerance,
) -> Result<Root<T>, E> {
    let mut best = Root {
        x: hi,
        g: ghi,
        value: at_hi,
        iterations: 0,
        converged: false,
    };
    let mut side = 0i8;
    for k in 1..=tol.max_iterations {
        let x = if (ghi - glo).abs() > 0.0 {
            (lo - glo * (hi - lo) / (ghi - glo)).clamp(lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo))
        } else {
            0.5 * (lo + hi)
        };
        let (gx, value) = g(x)?;
        let converged = gx.abs() <= tol.g || hi - lo <= tol.x;
        best = Root {
            x,
            g: gx,
            value,
            iterations: k,
            converged,
        };
        if converged {
            break;
        }
        if gx.signum() == glo.signum() {
            lo = x;
            glo = gx;
            if side == -1 {
                ghi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            ghi = gx;
            if side == 1 {
                glo *= 0.5;
            }
            side = 1;
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use crate::simulate::events::{Tolerance, illinois};

    /// g(x) = x³ − 2 on \[1, 2\], with its value x².
    fn cubic(x: f64) -> Result<(f64, f64), ()> {
        Ok((x * x * x - 2.0, x * x))
    }

    /// The root 2^(1/3) of x³ − 2, to the tolerance on g, in few iterations.
    #[test]
    fn finds_the_cube_root_of_two() {
        let tol = Tolerance {
            g: 1e-14,
            x: 0.0,
            max_iterations: 100,
        };
        let root = illinois(cubic, (1.0, -1.0), (2.0, 6.0), 4.0, tol).unwrap();
        let exact = 2f64.cbrt();
        assert!(root.converged);
        assert!((root.x - exact).abs() <= 1e-14, "{} vs {exact}", root.x);
        assert!(root.g.abs() <= 1e-14);
        assert_eq!(root.value, root.x * root.x);
        assert!(root.iterations <= 12, "{} iterations", root.iterations);
    }

    /// A decreasing function (g(lo) > 0) works as well: 1 − x³/8 on \[0, 3\], root 2.
    #[test]
    fn finds_a_root_of_a_decreasing_cubic() {
        let g = |x: f64| Ok::<_, ()>((1.0 - x * x * x / 8.0, ()));
        let tol = Tolerance {
            g: 1e-15,
            x: 0.0,
            max_iterations: 100,
        };
        let root = illinois(g, (0.0, 1.0), (3.0, 1.0 - 27.0 / 8.0), (), tol).unwrap();
        assert!(root.converged);
        assert!((root.x - 2.0).abs() <= 1e-14, "{}", root.x);
    }

    /// The iteration cap is reported, not silent: the last iterate with `converged` false.
    #[test]
    fn reports_the_iteration_cap() {
        let tol = Tolerance {
            g: 1e-14,
            x: 0.0,
            max_iterations: 2,
        };
        let root = illinois(cubic, (1.0, -1.0), (2.0, 6.0), 4.0, tol).unwrap();
        assert!(!root.converged);
        assert_eq!(root.iterations, 2);
        assert!(root.x > 1.0 && root.x < 2.0);
    }

    /// An error of the function stops the iteration with it.
    #[test]
    fn passes_errors_on() {
        let tol = Tolerance {
            g: 1e-14,
            x: 0.0,
            max_iterations: 100,
        };
        let g = |x: f64| {
            if x > 1.1 {
                Err("fails")
            } else {
                Ok((x - 2.0, ()))
            }
        };
        let r = illinois(g, (1.0, -1.0), (2.0, 6.0), (), tol);
        assert_eq!(r, Err("fails"));
    }
}
