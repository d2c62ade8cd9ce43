//! What the whole-horizon inverse returns ([`HorizonOutcome`]; the stable inverse's solve
//! too), and the rows it writes from the run it ends with.

use super::problem::{Problem, Run};
use crate::inverse::bisection::row;
use crate::inverse::outcome::InverseOutcome;
use crate::rigid::RigidRow;
use crate::trajectory::Trajectory;

/// Why the iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The relative cost decrease fell below [`super::COST_TOLERANCE`].
    Converged,
    /// μ exceeded [`super::MU_MAX`] without a decrease.
    Stalled,
    /// The iteration cap.
    IterationCap,
    /// The first forward run failed (see the outcome's failure).
    Failed,
}

impl Stop {
    /// A short name for the summary.
    pub fn name(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::Stalled => "stalled",
            Stop::IterationCap => "iteration cap",
            Stop::Failed => "failed",
        }
    }
}

/// The result: the rows in the paper's algorithm's form, and the solver's own figures.
#[derive(Clone, Debug)]
pub struct HorizonOutcome {
    /// Rows t_0 … t_m (`iterations`: the LM iterations, 0 on row 0; `integrations`: the
    /// forward integrations of that grid step).
    pub inverse: InverseOutcome,
    /// Levenberg–Marquardt iterations (Jacobians formed), both phases.
    pub iterations: usize,
    /// Of those, the iterations of the coarse phase (see the module docs).
    pub coarse_iterations: usize,
    /// The accepted costs of the final phase at the solver's substeps, the first at the forces
    /// it starts from (the coarse phase's, or the reference forces without one) \[m²\].
    pub costs: Vec<f64>,
    /// Why it stopped.
    pub stop: Stop,
    /// The pre-actuation forces (t_j, F_j), t_j = −(n_pre − j)·Δt, j = 1…n_pre (each held
    /// over (t_j − Δt, t_j]); empty without pre-actuation.
    pub pre: Vec<(f64, [f64; 2])>,
    /// max_i |χ^C(t_i) − χ^refined(t_i)| \[m\]: the tip of the solver's run against a replay
    /// of its forces with [`super::REFINE`]× the substeps; `None` if that replay failed.
    pub refined_difference: Option<f64>,
    /// max_i |χ(t_i) − χ^refined(t_i)| on \[0, T\] \[m\]: the same replay against the path;
    /// `None` if it failed.
    pub refined_tip_error: Option<f64>,
    /// Forward runs of the whole horizon (the last is the self-check).
    pub rollouts: usize,
    /// With a coarse phase: its final cost at its own substeps and the cost of the same forces
    /// at the solver's \[m²\] (the final phase's start). A large factor between them marks the
    /// C_PR runs that missed the targets, but held-out runs that met them easily had large
    /// factors too, so it is reported, not judged (docs/horizon.md, "Sensitivity to λ from the
    /// fixed start").
    pub coarse_transfer: Option<(f64, f64)>,
    /// The substeps per grid step of the forces' final run (the settings' unless the stable
    /// inverse raised them for its self-check): the value `flexlink simulate --substeps` needs.
    pub substeps: usize,
}

impl HorizonOutcome {
    /// The outcome of a solve that has not started: nothing counted, stopped as failed,
    /// `substeps` those of the settings.
    pub(crate) fn new(substeps: usize) -> HorizonOutcome {
        HorizonOutcome {
            inverse: InverseOutcome::empty(),
            iterations: 0,
            coarse_iterations: 0,
            costs: vec![],
            stop: Stop::Failed,
            pre: vec![],
            refined_difference: None,
            refined_tip_error: None,
            rollouts: 0,
            coarse_transfer: None,
            substeps,
        }
    }

    /// Fills the outcome's rows (SPEC §4) and forward-integration count from the `run` of
    /// `forces` on `problem` it ends with: `rigid[i]` is the rigid motion at the run's grid
    /// index `first + i`, row 0 carries its rigid force, row i > 0 the force held before it.
    pub(crate) fn finish(
        &mut self,
        problem: &Problem,
        trajectory: &Trajectory,
        rigid: &[RigidRow],
        run: &Run,
        forces: &[[f64; 2]],
        first: usize,
    ) {
        let model = problem.model;
        self.inverse.forward_integrations = self.rollouts * problem.unknowns();
        for s in run
            .states
            .iter()
            .chain(run.calls.iter().flatten().map(|c| &c.output))
        {
            self.inverse.note_rate(model, s);
        }
        let (iterations, integrations) = (self.iterations, self.rollouts);
        self.inverse.rows = rigid
            .iter()
            .enumerate()
            .map_while(|(i, r)| {
                let s = run.states.get(first + i)?;
                Some(if i == 0 {
                    row(model, s, r, r.f, trajectory, 0, 0)
                } else {
                    let f = forces[first + i - 1];
                    row(model, s, r, f, trajectory, iterations, integrations)
                })
            })
            .collect();
    }
}
