//! The continuation ([`super`], "Continuation"): the growing prefixes of the horizon solved
//! in turn, each from the forces of the one before.

use super::levenberg_marquardt::{LmContext, Rule};
use super::problem::Problem;

/// The prefixes of the continuation, in grid steps of the m-step horizon: j·m/W for
/// j = 1…W − 1 (W = `windows`, none for W ≤ 1), each at least one step, ascending, distinct.
pub fn continuation_windows(m: usize, windows: usize) -> Vec<usize> {
    let mut v: Vec<usize> = vec![];
    for j in 1..windows {
        let w = (j * m).div_ceil(windows).clamp(1, m);
        if w < m && !v.contains(&w) {
            v.push(w);
        }
    }
    v
}

/// Solves the prefixes of `problem` over the first `unknowns` held forces (for each entry, in
/// turn) at `substeps`, each by Levenberg–Marquardt ending by `rule` from `forces`, which it
/// updates: a prefix's forces, and the forces after it shifted by its last correction,
/// F_j ← F_j + (F_w^new − F_w^old). A prefix the simulator cannot integrate is skipped (the
/// forces that it can are kept). Its iterations count as the coarse phase's.
pub(crate) fn solve_prefixes(
    problem: &Problem,
    ctx: &mut LmContext,
    forces: &mut [[f64; 2]],
    unknowns: &[usize],
    substeps: usize,
    rule: Rule,
) {
    for &p in unknowns {
        let sub = problem.prefix(p, substeps);
        let mut head = forces[..sub.unknowns()].to_vec();
        let lm = sub.levenberg_marquardt(ctx, &mut head, rule);
        ctx.out.coarse_iterations += lm.iterations;
        if lm.failure.is_some() {
            continue;
        }
        let last = head.len() - 1;
        let shift = [
            head[last][0] - forces[last][0],
            head[last][1] - forces[last][1],
        ];
        forces[..head.len()].copy_from_slice(&head);
        for f in &mut forces[head.len()..] {
            f[0] += shift[0];
            f[1] += shift[1];
        }
    }
}
