//! Planar kinematics of the two-link robot (paper appendix H01, H12; eqs. 5 and 7).
//!
//! The four configurations differ only here, as data: which joint coordinate turns or slides
//! what. Everything downstream (energies, matrices, dynamics) is one code path.
//!
//! - P joint 1: link 1 slides along the base Y axis, pointing at the fixed angle α0:
//!   O1 = (L1·cos α0, L1·sin α0 + d1).
//! - R joint 1: link 1 turns by θ1 about O: O1 = L1·(cos θ1, sin θ1).
//! - R joint 2: frame 2 turns by θ2 relative to frame 1; P joint 2: frame 2 is at the fixed
//!   angle β0 to frame 1 and link 2 slides along X2 through the hub at O1 = O2.
//! - A material point s ∈ \[0, L2\] of link 2 sits in frame 2 at (s, w(s)) for an R joint 2 and at
//!   (s − L2 + d2, w(s)) for a P joint 2 (paper eq. 5).
//!
//! The RR and PP matrices of the paper's appendix are mis-typeset; they are read as
//! H01^RR = H01^RP, H12^RR = H12^PR, H01^PP = H01^PR, H12^PP = H12^RP (SPEC §1).

use crate::ad::Real;
use crate::robot::{Configuration, JointKind};

/// Fixed geometry of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// The configuration (joint types).
    pub configuration: Configuration,
    /// L1: length of link 1 \[m\].
    pub l1: f64,
    /// L2: length of link 2 \[m\].
    pub l2: f64,
    /// α0: fixed angle of link 1 for a P joint 1 \[rad\] (0 otherwise).
    pub alpha0: f64,
    /// β0: fixed angle between X1 and X2 for a P joint 2 \[rad\] (0 otherwise).
    pub beta0: f64,
}

/// The moving frame X2 O2 Y2 of link 2 in the base frame: origin O2 = O1 \[m\] and the direction
/// cosines of its absolute angle φ (φ = α0 or θ1, plus θ2 or β0).
#[derive(Clone, Copy, Debug)]
pub struct Frame<D> {
    /// O2 = O1 in base coordinates \[m\].
    pub origin: [D; 2],
    /// cos φ.
    pub cos: D,
    /// sin φ.
    pub sin: D,
}

impl<D: Real> Frame<D> {
    /// Base coordinates \[m\] of the point with frame-2 coordinates `(x, y)` \[m\] (paper eq. 7).
    #[inline(always)]
    pub fn to_base(&self, x: D, y: D) -> [D; 2] {
        [
            self.origin[0] + self.cos * x - self.sin * y,
            self.origin[1] + self.sin * x + self.cos * y,
        ]
    }
}

impl Geometry {
    /// The frame of link 2 for joint coordinates `(q1, q2)` \[m or rad\] (H01·H12).
    pub fn link2_frame<D: Real>(&self, q1: D, q2: D) -> Frame<D> {
        let (phi1, origin) = match self.configuration.joint1() {
            JointKind::Prismatic => {
                let (s, c) = self.alpha0.sin_cos();
                (
                    D::from(self.alpha0),
                    [D::from(self.l1 * c), q1 + self.l1 * s],
                )
            }
            JointKind::Revolute => (q1, [q1.cos() * self.l1, q1.sin() * self.l1]),
        };
        let phi = match self.configuration.joint2() {
            JointKind::Revolute => phi1 + q2,
            JointKind::Prismatic => phi1 + self.beta0,
        };
        Frame {
            origin,
            cos: phi.cos(),
            sin: phi.sin(),
        }
    }

    /// The frame-2 abscissa \[m\] of material coordinate `s` \[m\] of link 2 (paper eq. 5):
    /// `s` for an R joint 2, `s − L2 + d2` for a P joint 2 (`q2` = d2).
    #[inline(always)]
    pub fn abscissa<D: Real>(&self, q2: D, s: f64) -> D {
        match self.configuration.joint2() {
            JointKind::Revolute => D::from(s),
            JointKind::Prismatic => q2 + (s - self.l2),
        }
    }

    /// Base coordinates \[m\] of material point `s` \[m\] of link 2 with flexural displacement `w` \[m\].
    #[inline(always)]
    pub fn link2_point<D: Real>(&self, frame: &Frame<D>, q2: D, s: f64, w: D) -> [D; 2] {
        frame.to_base(self.abscissa(q2, s), w)
    }

    /// Base coordinates \[m\] of the point at distance `sigma` \[m\] from the joint-1 axis along
    /// link 1 (σ = L1 is O1).
    pub fn link1_point<D: Real>(&self, q1: D, sigma: f64) -> [D; 2] {
        match self.configuration.joint1() {
            JointKind::Prismatic => {
                let (s, c) = self.alpha0.sin_cos();
                [D::from(sigma * c), q1 + sigma * s]
            }
            JointKind::Revolute => [q1.cos() * sigma, q1.sin() * sigma],
        }
    }

    /// The rigid tip χ \[m\] (u ≡ 0) for joint coordinates `(q1, q2)`.
    pub fn rigid_tip<D: Real>(&self, q1: D, q2: D) -> [D; 2] {
        let f = self.link2_frame(q1, q2);
        self.link2_point(&f, q2, self.l2, D::from(0.0))
    }
}
