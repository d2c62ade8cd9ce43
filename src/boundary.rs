//! Boundary conditions of link 2 (paper §"Boundary conditions"; SPEC §1).
//!
//! - R joint 2 (PR, RR): link 2 is clamped at O2, u1 = u2 = 0 always.
//! - P joint 2 (RP, PP): the hub is rigid and sits at material coordinate s_h = L2 − d2. Every
//!   node k with s_k = k·le ≤ s_h is clamped (w = ∂w/∂s = 0); the others are free. The free set
//!   changes with d2: a time-dependent boundary condition.
//!
//! - P joint 2 with the hub-aligned link 2 ([`crate::model::aligned`]): node 0 sits at the hub
//!   and is always clamped; below the shortest free length d_min every node is clamped.
//!
//! Rounding: a node is taken as inside the hub when s_k ≤ s_h + [`HUB_TOLERANCE`]·L2, so that a
//! node exactly at the hub (d2 a multiple of le, as on the paper's C_RP path at d2 = 0) is
//! clamped whatever the last bit of d2.

use crate::kinematics::Geometry;
use crate::robot::JointKind;

/// Relative tolerance (of L2) for a node to count as inside the hub: 64 ulps of a length of
/// order L2, far below any physical resolution and far above rounding in s_h = L2 − d2.
pub const HUB_TOLERANCE: f64 = 64.0 * f64::EPSILON;

/// Where the clamp is, for a configuration and joint coordinate q2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clamp {
    /// Nodes 0 … `nodes − 1` are clamped (`nodes` ≥ 1).
    Nodes(usize),
    /// d2 < 0: the tip is drawn back behind the hub; every node is clamped (a warning case).
    Retracted,
    /// d2 > L2: the link would leave the hub (an error in the dynamics).
    OutOfLink,
}

/// The clamp for `n` elements at joint coordinate `q2` \[rad or m\]: of length L2/n (the paper's
/// node clamp, `min_free` = `None`), or hub-aligned with shortest free length `min_free` \[m\].
pub fn clamp(geometry: &Geometry, n: usize, q2: f64, min_free: Option<f64>) -> Clamp {
    match geometry.configuration.joint2() {
        JointKind::Revolute => Clamp::Nodes(1),
        JointKind::Prismatic => {
            let l2 = geometry.l2;
            let tol = HUB_TOLERANCE * l2;
            if q2 > l2 + tol {
                return Clamp::OutOfLink;
            }
            if q2 < -tol {
                return Clamp::Retracted;
            }
            if let Some(d_min) = min_free {
                return Clamp::Nodes(if q2 <= d_min + tol { n + 1 } else { 1 });
            }
            let sh = l2 - q2;
            let le = l2 / n.max(1) as f64;
            let inside = (0..=n).filter(|&k| k as f64 * le <= sh + tol).count();
            Clamp::Nodes(inside.max(1))
        }
    }
}

impl Clamp {
    /// Number of clamped nodes (counted from node 0) for `n` elements.
    pub fn clamped_nodes(self, n: usize) -> usize {
        match self {
            Clamp::Nodes(k) => k.min(n + 1),
            Clamp::Retracted => n + 1,
            Clamp::OutOfLink => 0,
        }
    }

    /// Active (unclamped) 0-based indices into Q = \[q1, q2, u1, …, u_{2n+2}\], ascending.
    pub fn active(self, n: usize) -> Vec<usize> {
        let first_free = 2 + 2 * self.clamped_nodes(n);
        let mut a = vec![0, 1];
        a.extend(first_free..2 * n + 4);
        a
    }
}

/// A hub event ahead of a state with `clamped` nodes clamped: the d2 \[m\] at which it happens
/// and the clamped count after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Threshold {
    /// d2 at the event \[m\].
    pub d2: f64,
    /// Nodes clamped after it.
    pub clamped: usize,
}

/// The next capture (d2 falling to `Threshold::d2`) and release (d2 rising above it) from a state
/// with `clamped` nodes clamped, for `n` elements; a release with `clamped` 0 is the link leaving
/// the hub (an error). `release_margin` \[m\] puts a release just beyond the node, so that the
/// clamp after it counts the node as free. The paper's clamp captures and releases one node at a
/// time at s_k = s_h; the hub-aligned link 2 all of nodes 1…n at once at d2 = d_min.
pub fn thresholds(
    geometry: &Geometry,
    n: usize,
    clamped: usize,
    min_free: Option<f64>,
    release_margin: f64,
) -> (Option<Threshold>, Threshold) {
    let l2 = geometry.l2;
    let out = Threshold {
        d2: l2 + release_margin,
        clamped: 0,
    };
    if let Some(d_min) = min_free {
        return if clamped <= 1 {
            (
                Some(Threshold {
                    d2: d_min,
                    clamped: n + 1,
                }),
                out,
            )
        } else {
            (
                None,
                Threshold {
                    d2: d_min + release_margin,
                    clamped: 1,
                },
            )
        };
    }
    let le = l2 / n.max(1) as f64;
    let capture = (clamped <= n).then(|| Threshold {
        d2: l2 - clamped as f64 * le,
        clamped: clamped + 1,
    });
    let release = if clamped <= 1 {
        out
    } else {
        Threshold {
            d2: l2 - (clamped - 1) as f64 * le + release_margin,
            clamped: clamped - 1,
        }
    };
    (capture, release)
}
