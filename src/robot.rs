//! The robot (SPEC §1): its joint types, the rigid link 1, the flexible link 2, the payload, the
//! fixed angles, the damping and gravity — the physical description every layer above builds on.
//!
//! This module is the ground floor: it names no other module of the crate. The scene reader
//! (`crate::scene`) fills these types from TOML; the model (`crate::model`), the kinematics, the
//! integrators and the solvers take them. Units are SI throughout: m, kg, s, rad, N, N·m.

use std::fmt;

/// The robot's joint types, joint 1 first (SPEC §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Configuration {
    /// revolute–revolute: q = (θ1, θ2)
    RR,
    /// revolute–prismatic: q = (θ1, d2), fixed angle β0
    RP,
    /// prismatic–revolute: q = (d1, θ2), fixed angle α0
    PR,
    /// prismatic–prismatic: q = (d1, d2), fixed angles α0, β0
    PP,
}

/// The type of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// turns about its axis; coordinate θ \[rad\], generalized force τ \[N·m\]
    Revolute,
    /// slides along its axis; coordinate d \[m\], generalized force F \[N\]
    Prismatic,
}

impl Configuration {
    /// All four configurations, in the order the SPEC lists them.
    pub const ALL: [Configuration; 4] = [
        Configuration::RR,
        Configuration::RP,
        Configuration::PR,
        Configuration::PP,
    ];

    /// The type of joint 1.
    pub fn joint1(self) -> JointKind {
        match self {
            Configuration::RR | Configuration::RP => JointKind::Revolute,
            Configuration::PR | Configuration::PP => JointKind::Prismatic,
        }
    }

    /// The type of joint 2.
    pub fn joint2(self) -> JointKind {
        match self {
            Configuration::RR | Configuration::PR => JointKind::Revolute,
            Configuration::RP | Configuration::PP => JointKind::Prismatic,
        }
    }

    /// The name as written in scene files: `"RR"`, `"RP"`, `"PR"` or `"PP"`.
    pub fn name(self) -> &'static str {
        match self {
            Configuration::RR => "RR",
            Configuration::RP => "RP",
            Configuration::PR => "PR",
            Configuration::PP => "PP",
        }
    }

    /// The configuration of a name as written in scene files (exact, upper case).
    pub fn from_name(name: &str) -> Option<Configuration> {
        Configuration::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the fixed angle α0 (direction of link 1 on a sliding joint 1) is used: PR, PP.
    pub fn uses_alpha0(self) -> bool {
        self.joint1() == JointKind::Prismatic
    }

    /// Whether the fixed angle β0 (slide axis X2 against X1) is used: RP, PP.
    pub fn uses_beta0(self) -> bool {
        self.joint2() == JointKind::Prismatic
    }

    /// Whether the rigid inverse kinematics has two solutions, so that `joints.branch` picks
    /// one: RR (sign of θ2) and PR (sign of sin(α0 + θ2)). RP and PP have one solution and do
    /// not take `branch`.
    pub fn uses_branch(self) -> bool {
        self.joint2() == JointKind::Revolute
    }
}

impl fmt::Display for Configuration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which of the two rigid inverse-kinematics solutions to take (SPEC §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    /// RR: θ2 ≥ 0; PR: sin(α0 + θ2) ≥ 0
    Positive,
    /// RR: θ2 < 0; PR: sin(α0 + θ2) < 0
    Negative,
}

impl Branch {
    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Branch::Positive => "positive",
            Branch::Negative => "negative",
        }
    }
}

/// Where link 2's elements sit relative to the hub of a P joint 2 (SPEC §1, `link2.hub`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Hub {
    /// The paper's clamp: n material elements over the whole link, every node inside the hub
    /// clamped (captured and released as d2 changes). The only model of an R joint 2, whose
    /// link 2 is clamped at the joint.
    #[default]
    Nodes,
    /// The n elements cover the free part from the hub to the tip and move with it: the clamp is
    /// exactly at the hub (`crate::model::aligned`). The scene reader's default for a P joint 2.
    Aligned,
}

impl Hub {
    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Hub::Nodes => "nodes",
            Hub::Aligned => "aligned",
        }
    }
}

/// `[link1]`: the rigid uniform rod from the joint-1 axis to O1.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Link1 {
    /// L1: length of link 1 \[m\], > 0
    pub length: f64,
    /// m1: mass of link 1 \[kg\], ≥ 0
    pub mass: f64,
}

/// `[link2]`: the flexible Euler–Bernoulli link.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Link2 {
    /// L2: length of link 2 \[m\], > 0
    pub length: f64,
    /// m2: mass per length of link 2 \[kg/m\], > 0
    pub mass_per_length: f64,
    /// E: Young's modulus \[N/m²\], > 0
    pub youngs_modulus: f64,
    /// I: second moment of area of the section \[m⁴\], > 0
    pub second_moment: f64,
    /// n: number of finite elements, 0 ≤ n ≤ 400; 0 gives the rigid robot
    pub elements: usize,
    /// whether to add the geometric (centrifugal) stiffening of the beam; default `false`,
    /// the paper's linear beam
    pub geometric_stiffening: bool,
    /// the hub model of a P joint 2; default [`Hub::Aligned`] (SPEC §1; `"nodes"` is the
    /// paper's); [`Hub::Nodes`] for an R joint 2
    pub hub: Hub,
}

/// `[payload]`: a point mass at the tip.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Payload {
    /// mt: payload mass \[kg\], ≥ 0
    pub mass: f64,
}

/// `[joints]`: fixed angles and the inverse-kinematics branch. An angle the configuration does
/// not use is 0.0; so is one that the scene omits.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Joints {
    /// α0: angle of link 1 for a prismatic joint 1 (PR, PP) \[rad\]; default 0
    pub alpha0: f64,
    /// β0: angle of the slide axis X2 against X1 for a prismatic joint 2 (RP, PP) \[rad\];
    /// default 0
    pub beta0: f64,
    /// inverse-kinematics branch (RR, PR); default [`Branch::Positive`]
    pub branch: Branch,
}

impl Default for Joints {
    fn default() -> Self {
        Joints {
            alpha0: 0.0,
            beta0: 0.0,
            branch: Branch::Positive,
        }
    }
}

/// `[damping]`: Rayleigh damping D = α·M(Q) + β·K (paper eq. 4). A key left out of a present
/// section is 0 (`alpha`, `beta`) or `true` (`joints`); a scene without the section has no
/// damping.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Damping {
    /// α: mass-proportional coefficient \[1/s\], ≥ 0; default 0
    pub alpha: f64,
    /// β: stiffness-proportional coefficient \[s\], ≥ 0; default 0
    pub beta: f64,
    /// whether α·M acts on the joint coordinates too (the paper's reading, default `true`)
    /// or only on the elastic block (`false`)
    pub joints: bool,
}

/// The robot of a scene: everything [`crate::model::Model`] is built from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Robot {
    /// the joint types
    pub configuration: Configuration,
    /// the rigid link 1
    pub link1: Link1,
    /// the flexible link 2
    pub link2: Link2,
    /// the tip payload, if any
    pub payload: Option<Payload>,
    /// fixed angles and IK branch (defaults when the section is absent)
    pub joints: Joints,
    /// Rayleigh damping, if any
    pub damping: Option<Damping>,
    /// (gx, gy): gravity in the base frame \[m/s²\], if any (the default plane is horizontal)
    pub gravity: Option<[f64; 2]>,
}

impl Robot {
    /// The number of link 2's finite elements, n (0 for the rigid robot).
    pub fn elements(&self) -> usize {
        self.link2.elements
    }

    /// The payload mass mt \[kg\] (0 without a payload).
    pub fn payload_mass(&self) -> f64 {
        self.payload.as_ref().map_or(0.0, |p| p.mass)
    }
}
