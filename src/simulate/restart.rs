//! Consistent accelerations at a start or restart: Q̈ on the free set from the equations of
//! motion at the state, with the factored system kept for the last state restarted.

use super::error::SimError;
use crate::integrate::State;
use crate::model::Model;

/// The last state restarted, with its M_ff factor and force-free residual
/// ([`Model::acceleration_system`]).
pub(super) struct RestartCache {
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    acc: Vec<f64>,
    free: Vec<usize>,
    system: crate::dynamics::AccelerationSystem,
}

/// Sets Q̈ of `s` on `free` (its free entries zeroed first) to the consistent accelerations
/// under the joint forces `force`, and a = Q̈; the system is taken from `cache` when it holds
/// this state, else formed and kept there.
pub(super) fn consistent_accelerations(
    cache: &mut Option<RestartCache>,
    model: &Model,
    s: &mut State,
    free: Vec<usize>,
    force: [f64; 2],
) -> Result<(), SimError> {
    for &i in &free {
        s.acc[i] = 0.0;
    }
    let hit = cache.as_ref().is_some_and(|c| {
        c.t == s.t && c.free == free && c.q == s.q && c.v == s.v && c.acc == s.acc
    });
    if !hit {
        let system = model
            .acceleration_system(&s.q, &s.v, &s.acc, &free)
            .ok_or(SimError::SingularInitial)?;
        *cache = Some(RestartCache {
            t: s.t,
            q: s.q.clone(),
            v: s.v.clone(),
            acc: s.acc.clone(),
            free,
            system,
        });
    }
    let c = cache.as_ref().expect("filled above");
    c.system
        .solve(force, &mut s.acc)
        .ok_or(SimError::SingularInitial)?;
    s.a = s.acc.clone();
    Ok(())
}
