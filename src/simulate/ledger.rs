//! The energy ledger of a run, booked step by step: the work of the joint forces (exact for
//! a zero-order hold, trapezoidal otherwise) and the damping dissipation ∫Q̇ᵀDQ̇ dt
//! (trapezoidal), with (E, Q̇ᵀDQ̇, joint forces) cached at the current state.

use super::drive::JointDrive;
use super::forces::ForceInput;
use super::outcome::Outcome;
use super::simulation::Simulation;
use crate::integrate::State;

impl Simulation<'_> {
    /// Books the step from `a` to `b`: work, dissipation, and the cache of (E, Q̇ᵀDQ̇, joint
    /// forces) at `b`; `jb`: the stepper's joint rows at `b` if it has them.
    pub(super) fn book(
        &mut self,
        a: &State,
        b: &State,
        force: &dyn Fn(f64) -> [f64; 2],
        jb: Option<[f64; 2]>,
        out: &mut Outcome,
    ) {
        if !self.booking {
            return;
        }
        let h = b.t - a.t;
        let here = |sim: &Self, s: &State, j: Option<[f64; 2]>| {
            let (e, p) = sim.model.energy_and_damping_power(&s.q, &s.v);
            let f = match (sim.prescribed(), j) {
                (true, Some(f)) => f,
                (true, None) => sim.joint_forces(s, [0.0; 2]),
                _ => [0.0; 2],
            };
            (e, p, f)
        };
        let pa = self.power.unwrap_or_else(|| here(self, a, None));
        let pb = here(self, b, jb);
        if self.prescribed() {
            let (fa, fb) = (pa.2, pb.2);
            out.work +=
                0.5 * h * (fa[0] * a.v[0] + fa[1] * a.v[1] + fb[0] * b.v[0] + fb[1] * b.v[1]);
        } else {
            let f = match self.drive {
                JointDrive::Forces(ForceInput::Table { linear: false, .. }) => force(b.t),
                JointDrive::Forces(fi) => fi.step_mean(a.t, b.t),
                JointDrive::Motion(_) => [0.0, 0.0],
            };
            out.work += f[0] * (b.q[0] - a.q[0]) + f[1] * (b.q[1] - a.q[1]);
        }
        out.dissipation += 0.5 * h * (pa.1 + pb.1);
        self.power = Some(pb);
    }
}
