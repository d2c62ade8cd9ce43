//! The stable inverse's simultaneous formulation: direct multiple shooting on the grid
//! (module docs of [`super`], "Method").
//!
//! # Unknowns and equations
//! A point holds the state x_j = (Q, Q̇) at every grid time t_j, j = 1…P (x_0, the start at
//! −T_pre, is fixed: the replay starts there), and the held forces F_j, j = 1…P. Interval j
//! is shot from the point's own x_{j−1} under F_j by the replay's integrator (generalized-α
//! at the solver's substeps, the accelerations restarted at t_{j−1} as every held step of a
//! replay restarts them, hub events included), reaching Φ_j(x_{j−1}, F_j). The equations are
//! the defects c_j = Φ_j − x_j = 0 (continuity: the point is a run of its forces), the tip
//! residuals w_i·(χ(t_i) − χ^C(x_i)) at the measured grid times and the force-increment
//! penalty, in least squares with the defects as constraints.
//!
//! # Newton
//! Each iteration shoots every interval from the point (the intervals are independent: they
//! run on all cores), linearizes each by the exact generalized-α linearization of its
//! substeps ([`grid_step_map`]), and solves the Gauss–Newton subproblem with the defects as
//! affine terms by the Riccati recursion ([`Lq`], "Defects") in O(P·d³). The step updates
//! states and forces together (no rollout: an interval's error is not carried, so the
//! non-minimum-phase zero dynamics cannot amplify it along the grid). A step is accepted
//! when it lowers the merit φ = |r|² + Σ_j |D·c_j|², r the tip and penalty residuals,
//! D = diag(ℓ on Q, ℓ·τ on Q̇) (ℓ = L1 + L2 the reach \[m\], τ = [`DEFECT_TIME`]) so that a
//! defect counts like the tip error it causes over τ ([`super::newton`]).
//!
//! The initial point is the rigid motion along the extended path, undeformed, with the rigid
//! forces ([`Point::rigid`]): no divergent rollout.

use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::integrate::{State, Stepper};
use crate::inverse::horizon::linearize::{Call, Recorder, Space, grid_step_map};
use crate::inverse::horizon::problem::{Problem, Run, norm2};
use crate::inverse::horizon::riccati::{Lq, Policy};
use crate::model::Model;
use crate::rigid::RigidRow;
use crate::simulate::{JointDrive, SimError, Simulation, forces::ForceInput};
use nalgebra::{DMatrix, DVector};

/// The time scale τ of the merit's velocity defects \[s\]: 0.1 s, a velocity defect weighted
/// like the displacement it makes over τ.
pub const DEFECT_TIME: f64 = 0.1;

/// One interval shot from the point's own state: where it ends, the steps it took, the hub
/// nodes clamped after it.
#[derive(Clone, Debug)]
pub(crate) struct Shot {
    pub(crate) end: State,
    pub(crate) calls: Vec<Call>,
    pub(crate) clamped: usize,
}

/// A multiple-shooting point: the grid states x_0 … x_P, the held forces F_1 … F_P (index
/// j − 1) and the intervals shot from it.
#[derive(Clone, Debug)]
pub(crate) struct Point {
    pub(crate) states: Vec<State>,
    pub(crate) forces: Vec<[f64; 2]>,
    pub(crate) shots: Vec<Shot>,
}

/// Shoots one interval: from `start` (its t the interval's start) to `t_end` under the held
/// force `f` at `substeps` substeps, the clamp set from the start's d2 and the accelerations
/// restarted under `f`, recording the steps.
fn shoot(
    model: &Model,
    stepper: &mut GeneralizedAlpha,
    start: &State,
    t_end: f64,
    f: [f64; 2],
    substeps: usize,
) -> Result<Shot, SimError> {
    let drive = JointDrive::Forces(ForceInput::Zero);
    let mut sim = Simulation::new(model, &drive);
    let mut s = start.clone();
    sim.start(&mut s, f)?;
    stepper.reset();
    let mut rec = Recorder {
        inner: stepper,
        calls: vec![],
        on: true,
    };
    let trial = sim.trial(&mut rec, &s, t_end, substeps, f)?;
    Ok(Shot {
        end: trial.state,
        calls: rec.calls,
        clamped: trial.clamped,
    })
}

/// `work(j)` for j in 0..n on all cores, in order (deterministic: each j depends on its own
/// inputs only); the first error by index.
fn parallel<T: Send, E: Send>(
    n: usize,
    work: &(dyn Fn(usize) -> Result<T, E> + Sync),
) -> Result<Vec<T>, E> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, n.max(1));
    let chunk = n.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let range = (k * chunk).min(n)..((k + 1) * chunk).min(n);
                scope.spawn(move || range.map(work).collect::<Result<Vec<T>, E>>())
            })
            .collect();
        let mut out = Vec::with_capacity(n);
        for h in handles {
            match h.join() {
                Ok(part) => out.extend(part?),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        Ok(out)
    })
}

impl Point {
    /// The initial point: the start, then the rigid motion `rows` (at the grid indices 1…P)
    /// undeformed, with the rigid forces of `problem`'s reference.
    pub(crate) fn rigid(problem: &Problem, rows: &[RigidRow]) -> Point {
        let n = problem.model.dofs();
        let mut states = vec![problem.start.clone()];
        for (j, &t) in problem.times.iter().enumerate().skip(1) {
            let mut s = State::zeros(n);
            s.t = t;
            s.q[..2].copy_from_slice(&rows[j].state.q);
            s.v[..2].copy_from_slice(&rows[j].state.qd);
            states.push(s);
        }
        Point {
            states,
            forces: problem.reference.clone(),
            shots: vec![],
        }
    }

    /// The point of a run (its states and forces, its steps as the shots: no defect).
    pub(crate) fn of_run(run: Run) -> Point {
        let shots = run
            .calls
            .into_iter()
            .skip(1)
            .zip(run.states.iter().skip(1))
            .zip(run.clamped.iter().skip(1))
            .map(|((calls, end), &clamped)| Shot {
                end: end.clone(),
                calls,
                clamped,
            })
            .collect();
        Point {
            states: run.states,
            forces: run.forces,
            shots,
        }
    }

    /// Shoots every interval of the point on `problem` at its substeps with generalized-α
    /// of ρ∞ = `rho_inf`.
    pub(crate) fn shoot(&mut self, problem: &Problem, rho_inf: f64) -> Result<(), SimError> {
        let (model, k) = (problem.model, problem.substeps);
        let (states, forces, times) = (&self.states, &self.forces, &problem.times);
        self.shots = parallel(forces.len(), &|j| {
            let mut stepper = GeneralizedAlpha::new(rho_inf);
            shoot(model, &mut stepper, &states[j], times[j + 1], forces[j], k)
        })?;
        Ok(())
    }
}

/// The defect scaling D (module docs) of entry i of a grid state on u coordinates: ℓ on the Q
/// rows, ℓ·τ on the Q̇ rows.
fn defect_scale(problem: &Problem, u: usize, i: usize) -> f64 {
    let g = &problem.model.geometry;
    let reach = g.l1 + g.l2;
    if i < u { reach } else { reach * DEFECT_TIME }
}

/// |D·c|² of a defect c on `space` \[m²\].
fn scaled_defect(problem: &Problem, space: &Space, c: &DVector<f64>) -> f64 {
    let u = space.len();
    (0..2 * u)
        .map(|i| (defect_scale(problem, u, i) * c[i]).powi(2))
        .sum()
}

/// The defects c_j = Φ_j − x_j on (Q, Q̇) of the space, j = 1…P at index j − 1.
fn defects(point: &Point, space: &Space) -> Vec<DVector<f64>> {
    let u = space.len();
    point
        .shots
        .iter()
        .zip(&point.states[1..])
        .map(|(shot, x)| {
            DVector::from_fn(2 * u, |i, _| {
                let c = space.coords[i % u];
                if i < u {
                    shot.end.q[c] - x.q[c]
                } else {
                    shot.end.v[c] - x.v[c]
                }
            })
        })
        .collect()
}

/// The union of the free sets of a point's shots (and after each), as a space.
fn space(problem: &Problem, point: &Point) -> Space {
    let calls = point.shots.iter().flat_map(|s| &s.calls);
    problem.space_of(calls, point.shots.iter().map(|s| s.clamped))
}

/// A point's figures: its residuals r (tips at the measured indices, then the penalty), the
/// largest tip error on the measured rows `first..=last` \[m\], its defects and the merit φ.
pub(crate) struct Figures {
    pub(crate) residual: Vec<f64>,
    pub(crate) defects: Vec<DVector<f64>>,
    pub(crate) merit: f64,
    pub(crate) space: Space,
}

impl Figures {
    /// The figures of a shot point.
    pub(crate) fn of(problem: &Problem, point: &Point) -> Figures {
        let residual = problem.residual_at(&point.states, &point.forces);
        let space = space(problem, point);
        let defects = defects(point, &space);
        let merit = norm2(&residual)
            + defects
                .iter()
                .map(|c| scaled_defect(problem, &space, c))
                .sum::<f64>();
        Figures {
            residual,
            defects,
            merit,
            space,
        }
    }
}

/// The Gauss–Newton subproblem at a shot point: the maps of its intervals and its tips on the
/// figures' space; `None` if a step's matrix is singular.
pub(crate) struct Linearized {
    maps: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    tips: Vec<Option<(DMatrix<f64>, [f64; 2])>>,
    penalty: Vec<[f64; 2]>,
}

impl Linearized {
    /// Linearizes `point` (shot, with its `figures`) on `problem` for generalized-α's
    /// `coefficients`, the intervals on all cores.
    pub(crate) fn at(
        problem: &Problem,
        point: &Point,
        figures: &Figures,
        coefficients: [f64; 4],
    ) -> Option<Linearized> {
        let space = &figures.space;
        let maps = parallel(point.shots.len(), &|j| {
            let shot = &point.shots[j];
            let free = problem.free_after(shot.clamped);
            let x0 = &point.states[j];
            let (model, calls) = (problem.model, &shot.calls);
            grid_step_map(model, coefficients, space, x0, calls, &shot.end, &free, 1).ok_or(())
        })
        .ok()?;
        let (tips, penalty) =
            problem.measured_linearization(&point.states, &figures.residual, space);
        Some(Linearized {
            maps,
            tips,
            penalty,
        })
    }

    /// The step's policy at Marquardt damping `mu`: μ·diag(Q_uu) on the force steps,
    /// μ·D² on the state steps (D the merit's defect scaling); `None` if a stage is not
    /// positive definite.
    pub(crate) fn solve(&self, problem: &Problem, figures: &Figures, mu: f64) -> Option<Policy> {
        let u = figures.space.len();
        let damping: Vec<f64> = (0..2 * u)
            .map(|i| mu * defect_scale(problem, u, i).powi(2))
            .collect();
        Lq {
            maps: &self.maps,
            tips: &self.tips,
            weights: problem.weights,
            penalty: &self.penalty,
            smooth: problem.regularization == crate::inverse::horizon::spec::Regularization::Smooth,
            defects: &figures.defects,
            state_damping: &damping,
        }
        .solve(mu)
    }
}

impl Point {
    /// The point after the step `policy` (its open-loop state and force steps) on the space
    /// `space`, not yet shot.
    pub(crate) fn stepped(&self, policy: &Policy, space: &Space) -> Point {
        let u = space.len();
        let mut states = self.states.clone();
        for (j, dx) in policy.states.iter().enumerate() {
            let s = &mut states[j + 1];
            for (p, &c) in space.coords.iter().enumerate() {
                s.q[c] += dx[p];
                s.v[c] += dx[u + p];
            }
        }
        let forces = self
            .forces
            .iter()
            .zip(&policy.steps)
            .map(|(f, df)| [f[0] + df[0], f[1] + df[1]])
            .collect();
        Point {
            states,
            forces,
            shots: vec![],
        }
    }
}
