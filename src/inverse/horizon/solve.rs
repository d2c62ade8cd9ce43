//! The whole-horizon solver's loop ([`solve`]): the continuation, the coarse and the final
//! phase, the self-check (module docs of [`super`]).

use super::continuation::{continuation_windows, solve_prefixes};
use super::levenberg_marquardt::{LmContext, Rule};
use super::outcome::{HorizonOutcome, Stop};
use super::problem::{Problem, Run};
use super::settings::{COARSE_TOLERANCE, COARSEN, COST_TOLERANCE, Settings};
use super::setup::Setup;
use crate::model::Model;
use crate::trajectory::Trajectory;

/// The substeps of each Levenberg–Marquardt phase for the solver's `substeps` K (module docs):
/// ⌈K/[`COARSEN`]⌉ then K when K ≥ 2·[`COARSEN`], else K alone.
pub fn phase_substeps(substeps: usize) -> Vec<usize> {
    let k = substeps.max(1);
    if k >= 2 * COARSEN {
        vec![k.div_ceil(COARSEN), k]
    } else {
        vec![k]
    }
}

/// The most iterations [`solve`] can make (its progress counts up to this): the cap for each
/// Levenberg–Marquardt solve, i.e. each continuation prefix and each phase.
pub fn iteration_bound(settings: &Settings) -> usize {
    let prefixes = continuation_windows(settings.steps, settings.continuation).len();
    settings.max_iterations * (prefixes + phase_substeps(settings.substeps).len())
}

/// Solves the whole-horizon problem on `model` along `trajectory`. `progress(k, cost)` after
/// each iteration k.
pub fn solve(
    model: &Model,
    trajectory: &Trajectory,
    settings: Settings,
    progress: &mut dyn FnMut(usize, f64),
) -> HorizonOutcome {
    let mut out = HorizonOutcome::new(settings.substeps);
    let Setup {
        mut problem,
        rigid,
        n_pre,
        ..
    } = match Problem::set_up(model, trajectory, &settings.spec()) {
        Ok(s) => s,
        Err(e) => {
            out.inverse.failure = Some(e);
            return out;
        }
    };
    let mut ctx = LmContext::new(settings.rho_inf, settings.max_iterations, out, progress);
    let mut forces = problem.reference.clone();
    let phases = phase_substeps(problem.substeps);
    // Continuation: the growing prefixes of the horizon at the coarse substeps, each started
    // from the previous one's forces (see the module docs).
    let prefixes: Vec<usize> = continuation_windows(settings.steps, settings.continuation)
        .into_iter()
        .map(|w| n_pre + w)
        .collect();
    let coarse = Rule::Decrease(COARSE_TOLERANCE);
    solve_prefixes(
        &problem,
        &mut ctx,
        &mut forces,
        &prefixes,
        phases[0],
        coarse,
    );
    let (run, failed) = run_phases(&mut problem, &mut ctx, &mut forces, &phases);
    let mut out = ctx.out;
    if !failed {
        // Self-check: the same forces with the substeps refined.
        let rows = n_pre..n_pre + rigid.len();
        let path = n_pre..=n_pre + rigid.len().saturating_sub(1);
        let k = problem.substeps;
        let refined = problem.refined_difference(settings.rho_inf, &run, &forces, k, rows, path);
        out.refined_difference = refined.map(|r| r.difference);
        out.refined_tip_error = refined.map(|r| r.tip_error);
        out.rollouts += 1;
        out.substeps = problem.substeps;
        out.pre = (0..n_pre)
            .map(|j| (problem.times[j + 1], forces[j]))
            .collect();
    }
    out.finish(&problem, trajectory, &rigid, &run, &forces, n_pre);
    out
}

/// The coarse and the final phase (module docs): Levenberg–Marquardt from `forces` at each of
/// the `phases` substeps in turn, the coarse phase's transfer to the final one noted; the last
/// run, and whether a phase's first run failed (the outcome's failure then set).
fn run_phases(
    problem: &mut Problem,
    ctx: &mut LmContext,
    forces: &mut Vec<[f64; 2]>,
    phases: &[usize],
) -> (Run, bool) {
    let mut run = Run::empty();
    let mut coarse_end = None;
    for (phase, &k) in phases.iter().enumerate() {
        let last = phase + 1 == phases.len();
        problem.substeps = k;
        let tolerance = if last {
            COST_TOLERANCE
        } else {
            COARSE_TOLERANCE
        };
        let lm = problem.levenberg_marquardt(ctx, forces, Rule::Decrease(tolerance));
        let out = &mut ctx.out;
        if last {
            if let Some(c) = coarse_end {
                out.coarse_transfer = out.costs.first().map(|&f| (c, f));
            }
        } else {
            out.coarse_iterations += lm.iterations;
            coarse_end = out.costs.last().copied();
        }
        run = lm.run;
        if let Some(e) = lm.failure {
            out.stop = Stop::Failed;
            out.inverse.failure = Some(e.into());
            return (run, true);
        }
    }
    (run, false)
}
