//! The scalar type of the automatic-differentiation kernels.
//!
//! Only the kernels that are differentiated (kinematics, energies, shape functions) are generic;
//! assembly, solvers and I/O work on `f64`. num-dual's dual numbers of every order implement
//! [`Real`], so one kinematic routine yields positions (`f64`), Jacobians (`DualSVec64`),
//! velocity-product accelerations (`Dual2_64`) and second derivatives (`HyperDual64`).

use nalgebra::SVector;
use num_dual::{Derivative, DualNum, DualSVec};

/// A real scalar or a num-dual number over `f64`. Branch on `.re()` only.
pub trait Real: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Real for T {}

/// `x` seeded as the `i`-th independent variable of a `K`-dimensional first-order dual vector
/// over the scalar `T` (`f64`, or itself a dual number for nested derivatives).
#[inline]
pub fn seed<const K: usize, T: Real>(x: T, i: usize) -> DualSVec<T, K> {
    let v = SVector::<T, K>::from_fn(|r, _| T::from(if r == i { 1.0 } else { 0.0 }));
    DualSVec::new(x, Derivative::some(v))
}

/// `x` as a constant of a `K`-dimensional first-order dual vector.
#[inline]
pub fn constant<const K: usize, T: Real>(x: T) -> DualSVec<T, K> {
    DualSVec::new(x, Derivative::none())
}

/// The `i`-th partial derivative carried by a first-order dual vector (0 where none is stored).
#[inline]
pub fn partial<const K: usize, T: Real>(x: &DualSVec<T, K>, i: usize) -> T {
    x.eps.0.as_ref().map_or(T::from(0.0), |v| v[i])
}
