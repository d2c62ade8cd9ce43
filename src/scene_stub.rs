#![allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Configuration {
    RR,
    RP,
    PR,
    PP,
}
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}
impl Configuration {
    pub fn joint1(self) -> JointKind {
        match self {
            Self::RR | Self::RP => JointKind::Revolute,
            _ => JointKind::Prismatic,
        }
    }
    pub fn joint2(self) -> JointKind {
        match self {
            Self::RR | Self::PR => JointKind::Revolute,
            _ => JointKind::Prismatic,
        }
    }
}
pub struct Link1 {
    pub length: f64,
    pub mass: f64,
}
pub struct Link2 {
    pub length: f64,
    pub mass_per_length: f64,
    pub youngs_modulus: f64,
    pub second_moment: f64,
    pub elements: usize,
    pub geometric_stiffening: bool,
}
pub struct Payload {
    pub mass: f64,
}
pub struct Joints {
    pub alpha0: f64,
    pub beta0: f64,
}
pub struct Damping {
    pub alpha: f64,
    pub beta: f64,
    pub joints: bool,
}
pub struct Scene {
    pub source: String,
    pub configuration: Configuration,
    pub link1: Link1,
    pub link2: Link2,
    pub payload: Option<Payload>,
    pub joints: Joints,
    pub damping: Option<Damping>,
    pub gravity: Option<[f64; 2]>,
}
