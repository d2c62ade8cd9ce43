//! The hub clamp of a P joint 2: which nodes are clamped right now (0..clamped), the free
//! and clamped coordinates that makes, and a hub event applied to the state.

use super::error::SimError;
use super::events::Crossing;
use super::outcome::HubEvent;
use crate::integrate::State;
use crate::model::Model;

/// The clamp of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Clamp {
    /// Clamped nodes (0..clamped) right now.
    pub(super) clamped: usize,
    /// Whether link 2 has a moving hub (elastic coordinates and a P joint 2).
    pub(super) hub: bool,
}

impl Clamp {
    /// The clamp of `model` before its start: node 0.
    pub(super) fn new(model: &Model) -> Clamp {
        Clamp {
            clamped: 1,
            hub: model.elements > 0 && !model.is_revolute(1),
        }
    }

    /// Free coordinates: the joints unless `prescribed`, the unclamped elastic ones.
    pub(super) fn free(&self, model: &Model, prescribed: bool) -> Vec<usize> {
        let n = model.dofs();
        let mut f = Vec::with_capacity(n);
        if !prescribed {
            f.extend([0, 1]);
        }
        if model.elements > 0 {
            f.extend(2 + 2 * self.clamped..n);
        }
        f
    }

    /// Appends the clamped elastic coordinates (index, q = 0, q̇ = 0, q̈ = 0) to `out`.
    pub(super) fn fixed_into(&self, model: &Model, out: &mut Vec<(usize, f64, f64, f64)>) {
        if model.elements > 0 {
            for i in 2..2 + 2 * self.clamped {
                out.push((i, 0.0, 0.0, 0.0));
            }
        }
    }

    /// Sets the clamp from the state's d2 (a moving hub; [`SimError::OutOfLink`] if d2 is
    /// beyond L2).
    pub(super) fn set(&mut self, model: &Model, s: &State) -> Result<(), SimError> {
        if self.hub {
            if s.q[1] > model.geometry.l2 * (1.0 + crate::boundary::HUB_TOLERANCE) {
                return Err(SimError::OutOfLink { t: s.t, d2: s.q[1] });
            }
            self.clamped = model.clamp(s.q[1]).clamped_nodes(model.elements);
        }
        Ok(())
    }

    /// Applies the hub event `c` at the state `s` it was located on: a captured node's
    /// displacement, slope and their rates are set to zero, the clamp moves to `c.after`; the
    /// event, with the energy this removed \[J\].
    pub(super) fn apply(&mut self, model: &Model, s: &mut State, c: &Crossing) -> HubEvent {
        let e_before = model.total_energy(&s.q, &s.v);
        // the first node captured or released (the hub-aligned link 2 takes nodes 1…n at once)
        let node = if c.capture { self.clamped } else { c.after };
        if c.capture {
            for i in 2 + 2 * self.clamped..2 + 2 * c.after {
                s.q[i] = 0.0;
                s.v[i] = 0.0;
            }
        }
        self.clamped = c.after;
        let removed = e_before - model.total_energy(&s.q, &s.v);
        HubEvent {
            t: s.t,
            node,
            capture: c.capture,
            energy: removed,
        }
    }
}
