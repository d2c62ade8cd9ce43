//! The least-squares problem of the whole-horizon inverse ([`super`]) and the stable inverse:
//! its data (the fixed start or the pre-actuation's, the grid, the measured rows, the force
//! reference and the penalty weights; set up by [`super::setup`]), its forward runs (open-loop,
//! or closed-loop under a step's policy), its residual vector, its linearization about a run
//! ([`super::linearize`]) and the self-check of a run.

use super::linearize::{Call, Recorder, Space, grid_step_map, refresh_substeps, tip_jacobian};
use super::spec::Regularization;
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::integrate::{State, Stepper};
use crate::inverse::replay::REFINE;
use crate::model::Model;
use crate::simulate::{JointDrive, SimError, Simulation, forces::ForceInput};
use nalgebra::DMatrix;

/// One forward run: the states at the grid points, the forces it held and, when recorded,
/// the steps taken.
pub(crate) struct Run {
    pub(crate) states: Vec<State>,
    pub(crate) forces: Vec<[f64; 2]>,
    pub(crate) calls: Vec<Vec<Call>>,
    pub(crate) clamped: Vec<usize>,
}

/// The held force of a grid step from its index, the state and the force held before it.
pub(crate) type Control<'c> = dyn FnMut(usize, &State, [f64; 2]) -> [f64; 2] + 'c;

/// Why a rollout ended early.
pub(crate) enum Stopped {
    /// The simulator failed.
    Failed(SimError),
    /// The cost so far exceeded the rollout's limit.
    Exceeded,
}

/// A self-check's figures (module docs of [`super`]) \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Refined {
    /// max |χ^C(t_i) − χ^refined(t_i)|: the solver's run against the refined replay.
    pub(crate) difference: f64,
    /// max |χ(t_i) − χ^refined(t_i)| on \[0, T\]: the refined replay against the path.
    pub(crate) tip_error: f64,
}

/// A run linearized: the sensitivity space, the grid step maps and the measured tips.
pub(crate) struct Linear {
    pub(crate) space: Space,
    pub(crate) maps: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    pub(crate) tips: Vec<Option<(DMatrix<f64>, [f64; 2])>>,
    pub(crate) penalty: Vec<[f64; 2]>,
}

/// The fixed parts of the problem.
pub(crate) struct Problem<'a> {
    pub(crate) model: &'a Model,
    pub(crate) start: State,
    pub(crate) start_force: [f64; 2],
    /// Grid times, index 0 the start, 1…P the ends of the held steps.
    pub(crate) times: Vec<f64>,
    /// (index, χ, weight) of each measured state: the desired tip there and its residual's
    /// weight (1 on the path's \[0, T\]).
    pub(crate) measured: Vec<(usize, [f64; 2], f64)>,
    pub(crate) reference: Vec<[f64; 2]>,
    pub(crate) weights: [f64; 2],
    pub(crate) regularization: Regularization,
    pub(crate) substeps: usize,
}

impl Run {
    /// A run with no state.
    pub(crate) fn empty() -> Run {
        Run {
            states: vec![],
            forces: vec![],
            calls: vec![],
            clamped: vec![],
        }
    }
}

impl Problem<'_> {
    /// P, the held forces.
    pub(crate) fn unknowns(&self) -> usize {
        self.times.len() - 1
    }

    /// Substeps per evaluation of the residual Jacobians in the linearization, at the current
    /// substeps ([`refresh_substeps`] of the grid step).
    pub(crate) fn refresh(&self) -> usize {
        let dt = self.times.get(1).map_or(0.0, |t1| t1 - self.times[0]);
        refresh_substeps(dt, self.substeps)
    }

    /// A forward run of the whole horizon: the held force of grid step j + 1 (0-based j) is
    /// `control(j, x_j, F_j)` — the state at grid index j and the force held before it (the
    /// start force for j = 0).
    ///
    /// With a `limit` \[m²\] the run stops as [`Stopped::Exceeded`] as soon as the cost of the
    /// rows and forces so far exceeds it (a sum of squares only grows, so such a trial cannot
    /// be accepted; this keeps a wild trial from being integrated to its end).
    pub(crate) fn rollout(
        &self,
        stepper: &mut GeneralizedAlpha,
        control: &mut Control<'_>,
        substeps: usize,
        record: bool,
        limit: Option<f64>,
    ) -> (Run, Option<Stopped>) {
        let drive = JointDrive::Forces(ForceInput::Zero);
        let mut sim = Simulation::new(self.model, &drive);
        stepper.reset();
        let mut rec = Recorder {
            inner: stepper,
            calls: vec![],
            on: record,
        };
        let mut s = self.start.clone();
        let mut run = Run {
            states: vec![],
            forces: vec![],
            calls: vec![vec![]],
            clamped: vec![0],
        };
        if let Err(e) = sim.start(&mut s, self.start_force) {
            return (run, Some(Stopped::Failed(e)));
        }
        run.states.push(s.clone());
        let mut measured = self.measured.iter().peekable();
        let mut partial = 0.0;
        let mut prev = self.start_force;
        for j in 0..self.unknowns() {
            let f = control(j, &s, prev);
            match sim.trial(&mut rec, &s, self.times[j + 1], substeps, f) {
                Ok(trial) => {
                    sim.commit(&trial);
                    run.calls.push(std::mem::take(&mut rec.calls));
                    run.clamped.push(trial.clamped);
                    run.forces.push(f);
                    s = trial.state;
                    run.states.push(s.clone());
                    if let Some(limit) = limit {
                        partial += norm2(&self.penalty_residual(j, f, prev));
                        while let Some(&&(i, chi, w)) = measured.peek() {
                            if i > j + 1 {
                                break;
                            }
                            partial += norm2(&self.tip_residual(chi, w, &run.states[i]));
                            measured.next();
                        }
                        if partial > limit || partial.is_nan() {
                            return (run, Some(Stopped::Exceeded));
                        }
                    }
                    prev = f;
                }
                Err(e) => return (run, Some(Stopped::Failed(e))),
            }
        }
        (run, None)
    }

    /// The open-loop run of `forces`.
    pub(crate) fn open_loop(
        &self,
        stepper: &mut GeneralizedAlpha,
        forces: &[[f64; 2]],
        substeps: usize,
        record: bool,
    ) -> (Run, Option<SimError>) {
        let (run, stop) = self.rollout(stepper, &mut |j, _, _| forces[j], substeps, record, None);
        let failure = match stop {
            Some(Stopped::Failed(e)) => Some(e),
            _ => None,
        };
        (run, failure)
    }

    /// The residual vector r = (χ − χ^C at the measured rows; the weighted force penalty).
    pub(crate) fn residual(&self, run: &Run) -> Vec<f64> {
        self.residual_at(&run.states, &run.forces)
    }

    /// The residual vector of grid `states` and held `forces` (a run's, or a multiple-shooting
    /// point's).
    pub(crate) fn residual_at(&self, states: &[State], forces: &[[f64; 2]]) -> Vec<f64> {
        let mut r = Vec::with_capacity(2 * self.measured.len() + 2 * forces.len());
        for &(k, chi, w) in &self.measured {
            r.extend(self.tip_residual(chi, w, &states[k]));
        }
        for (j, f) in forces.iter().enumerate() {
            r.extend(self.penalty_residual(j, *f, self.held_before(forces, j)));
        }
        r
    }

    /// The self-check of `run`, the run of `forces` at `substeps` (module docs of [`super`]):
    /// the refined run, the same forces at [`REFINE`]× the substeps on a new generalized-α
    /// stepper of ρ∞ = `rho_inf`, against `run` at the grid indices `rows`, and against the
    /// path at the measured indices `path` (those of \[0, T\]); `None` if that run fails.
    pub(crate) fn refined_difference(
        &self,
        rho_inf: f64,
        run: &Run,
        forces: &[[f64; 2]],
        substeps: usize,
        rows: std::ops::Range<usize>,
        path: std::ops::RangeInclusive<usize>,
    ) -> Option<Refined> {
        let mut fine = GeneralizedAlpha::new(rho_inf);
        let (refined, fail) = self.open_loop(&mut fine, forces, substeps * REFINE, false);
        fail.is_none().then(|| Refined {
            difference: rows
                .map(|i| {
                    let a = self.model.tip(&run.states[i].q);
                    let b = self.model.tip(&refined.states[i].q);
                    (a[0] - b[0]).hypot(a[1] - b[1])
                })
                .fold(0.0, f64::max),
            tip_error: self.tracking_error_at(&refined.states, *path.start(), *path.end()),
        })
    }

    /// max |χ − χ^C| \[m\] of `run` over the measured indices a…b.
    pub(crate) fn tracking_error(&self, run: &Run, a: usize, b: usize) -> f64 {
        self.tracking_error_at(&run.states, a, b)
    }

    /// max |χ − χ^C| \[m\] of grid `states` over the measured indices a…b.
    pub(crate) fn tracking_error_at(&self, states: &[State], a: usize, b: usize) -> f64 {
        self.measured
            .iter()
            .filter(|m| (a..=b).contains(&m.0))
            .filter_map(|&(i, chi, _)| {
                let tip = self.model.tip(&states.get(i)?.q);
                Some((chi[0] - tip[0]).hypot(chi[1] - tip[1]))
            })
            .fold(0.0, f64::max)
    }

    /// The force held before grid step j + 1 (0-based j) under `forces`: F_j, or the start
    /// force for j = 0.
    pub(crate) fn held_before(&self, forces: &[[f64; 2]], j: usize) -> [f64; 2] {
        if j == 0 {
            self.start_force
        } else {
            forces[j - 1]
        }
    }

    /// w·(χ − χ^C) of a measured state (χ the desired tip there, w its weight).
    pub(crate) fn tip_residual(&self, chi: [f64; 2], w: f64, s: &State) -> [f64; 2] {
        let tip = self.model.tip(&s.q);
        [w * (chi[0] - tip[0]), w * (chi[1] - tip[1])]
    }

    /// W·(F_j − R_j) of the force `f` held over grid step j + 1 (0-based j), `prev` the force
    /// held before it (the start force for j = 0), the smooth reference's R_j.
    pub(crate) fn penalty_residual(&self, j: usize, f: [f64; 2], prev: [f64; 2]) -> [f64; 2] {
        let refv = match self.regularization {
            Regularization::Rigid => self.reference[j],
            Regularization::Smooth => prev,
        };
        [
            self.weights[0] * (f[0] - refv[0]),
            self.weights[1] * (f[1] - refv[1]),
        ]
    }

    /// The coordinates free after a step that ended with `clamped` clamped hub nodes: the
    /// joints and the nodes beyond them.
    pub(crate) fn free_after(&self, clamped: usize) -> Vec<usize> {
        let mut f = vec![0, 1];
        if self.model.elements > 0 {
            f.extend(2 + 2 * clamped..self.model.dofs());
        }
        f
    }

    /// The linearization of a recorded run with residuals `r`: the grid step maps on the union
    /// of its free sets and the tip Jacobians at the measured indices; `None` if a step's
    /// matrix is singular.
    pub(crate) fn linearize(&self, run: &Run, r: &[f64], coefficients: [f64; 4]) -> Option<Linear> {
        let model = self.model;
        let p = self.unknowns();
        let space = self.space_of(run.calls.iter().flatten(), run.clamped[1..].iter().copied());
        let mut maps = Vec::with_capacity(p);
        for j in 1..=p {
            maps.push(grid_step_map(
                model,
                coefficients,
                &space,
                &run.states[j - 1],
                &run.calls[j],
                &run.states[j],
                &self.free_after(run.clamped[j]),
                self.refresh(),
            )?);
        }
        let (tips, penalty) = self.measured_linearization(&run.states, r, &space);
        Some(Linear {
            space,
            maps,
            tips,
            penalty,
        })
    }

    /// The sensitivity space of recorded steps `calls` and the clamps `clamped` after grid
    /// steps: the union of their free sets.
    pub(crate) fn space_of<'c>(
        &self,
        calls: impl Iterator<Item = &'c Call>,
        clamped: impl Iterator<Item = usize>,
    ) -> Space {
        let n = self.model.dofs();
        let mut union = vec![false; n];
        for c in calls {
            for &i in &c.free {
                union[i] = true;
            }
        }
        for c in clamped {
            for i in self.free_after(c) {
                union[i] = true;
            }
        }
        Space::new((0..n).filter(|&i| union[i]).collect(), n)
    }

    /// The measured part of a linearization at the grid `states` with residuals `r` (tips at
    /// the measured indices, then the penalty; [`Problem::residual`]'s order) on `space`: the
    /// weighted tip Jacobian C_i and residual e_i at each measured index (`None` elsewhere),
    /// and the penalty residuals ρ_j, j = 1…P at index j − 1.
    #[allow(clippy::type_complexity)]
    pub(crate) fn measured_linearization(
        &self,
        states: &[State],
        r: &[f64],
        space: &Space,
    ) -> (Vec<Option<(DMatrix<f64>, [f64; 2])>>, Vec<[f64; 2]>) {
        let (u, d) = (space.len(), space.grid_dim());
        let mut tips = vec![None; self.unknowns() + 1];
        for (k, &(i, _, w)) in self.measured.iter().enumerate() {
            let t = tip_jacobian(self.model, &states[i].q, space);
            let mut c = DMatrix::zeros(2, d);
            c.columns_mut(0, u).copy_from(&(t * w));
            tips[i] = Some((c, [r[2 * k], r[2 * k + 1]]));
        }
        let ntip = 2 * self.measured.len();
        let penalty = (0..self.unknowns())
            .map(|j| [r[ntip + 2 * j], r[ntip + 2 * j + 1]])
            .collect();
        (tips, penalty)
    }

    /// The deviation z_j = (x_j − x̄_j, F_j − F̄_j) of a state and the force held before it
    /// from the linearized run's, x = (Q, Q̇) on the space (the grid step maps' state).
    pub(crate) fn deviation(
        &self,
        lin: &Linear,
        base: &Run,
        j: usize,
        s: &State,
        prev: [f64; 2],
    ) -> nalgebra::DVector<f64> {
        let u = lin.space.len();
        let d = lin.space.grid_dim();
        let mut z = nalgebra::DVector::zeros(d + 2);
        let b = &base.states[j];
        for (p, &c) in lin.space.coords.iter().enumerate() {
            z[p] = s.q[c] - b.q[c];
            z[u + p] = s.v[c] - b.v[c];
        }
        let fb = self.held_before(&base.forces, j);
        z[d] = prev[0] - fb[0];
        z[d + 1] = prev[1] - fb[1];
        z
    }
}

impl Problem<'_> {
    /// The same problem over its first `unknowns` held forces (the measured rows up to there),
    /// integrated with `substeps`.
    pub(crate) fn prefix(&self, unknowns: usize, substeps: usize) -> Problem<'_> {
        Problem {
            model: self.model,
            start: self.start.clone(),
            start_force: self.start_force,
            times: self.times[..=unknowns].to_vec(),
            measured: self
                .measured
                .iter()
                .copied()
                .filter(|m| m.0 <= unknowns)
                .collect(),
            reference: self.reference[..unknowns].to_vec(),
            weights: self.weights,
            regularization: self.regularization,
            substeps,
        }
    }
}

/// |r|², the cost of a residual vector r \[m²\].
pub(crate) fn norm2(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}
