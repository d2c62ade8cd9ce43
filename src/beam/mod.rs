//! Link 2 as Euler–Bernoulli beam elements: shape functions, quadrature, stiffness.
pub mod quadrature;
pub mod shape;
pub mod stiffness;
