//! What drives the joints, and the drive evaluated with its failures kept: the first drive
//! evaluation that is not finite is recorded ([`record`]) and the integrator sees NaN there.

use std::cell::Cell;
use std::rc::Rc;

use super::forces::ForceInput;
use crate::expr::{EvalError, Expr};
use crate::trajectory::MOTION_KEYS;

/// What drives the joints.
#[derive(Clone, Debug)]
pub enum JointDrive {
    /// Joint forces.
    Forces(ForceInput),
    /// Prescribed joint motions q1(t), q2(t); the joint forces are outputs.
    Motion([Expr; 2]),
}

/// Keeps the first of the drive errors in `cell`.
pub(super) fn record(cell: &Cell<Option<EvalError>>, e: EvalError) {
    let first = cell.take().unwrap_or(e);
    cell.set(Some(first));
}

/// The joint forces of `drive` at t (a prescribed motion: zero), NaN where the drive is not
/// finite, the error recorded in `failed`.
pub(super) fn checked_force(
    drive: &JointDrive,
    failed: Rc<Cell<Option<EvalError>>>,
) -> impl Fn(f64) -> [f64; 2] + '_ {
    move |t: f64| match drive {
        JointDrive::Forces(fi) => fi.checked_at(t).unwrap_or_else(|e| {
            record(&failed, e);
            [f64::NAN; 2]
        }),
        JointDrive::Motion(_) => [0.0, 0.0],
    }
}

/// The prescribed joint motions `e` at t: (joint, q, q̇, q̈) of each, NaN where not finite, the
/// error recorded in `failed`.
pub(super) fn motion_at(
    e: &[Expr; 2],
    t: f64,
    failed: &Cell<Option<EvalError>>,
) -> [(usize, f64, f64, f64); 2] {
    std::array::from_fn(|k| {
        let (q, v, a) = e[k]
            .checked_derivatives(MOTION_KEYS[k], t)
            .unwrap_or_else(|err| {
                record(failed, err);
                (f64::NAN, f64::NAN, f64::NAN)
            });
        (k, q, v, a)
    })
}

/// Sets the joint entries of `s` (Q, Q̇) from the prescribed motions `e` at s.t, in joint order;
/// the first that is not finite stops it.
pub(super) fn set_initial_motion(
    e: &[Expr; 2],
    s: &mut crate::integrate::State,
) -> Result<(), EvalError> {
    for (k, ek) in e.iter().enumerate() {
        let (q, v, _) = ek.checked_derivatives(MOTION_KEYS[k], s.t)?;
        s.q[k] = q;
        s.v[k] = v;
    }
    Ok(())
}
