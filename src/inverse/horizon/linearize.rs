//! The linearized one-step maps of the forward simulator, for the whole-horizon inverse.
//!
//! The forward evaluation is the real simulator ([`crate::simulate::Simulation::trial`]): a
//! [`Recorder`] wraps the generalized-α stepper and keeps, for every integrator step the
//! simulator accepted, its input state, step h, free set and force. Calls from the same input
//! state (step halving, the Illinois search of a hub event) replace each other, so the last one
//! — the one the simulator kept — remains.
//!
//! # One generalized-α step
//! With x = (Q, Q̇, Q̈, a) on the free coordinates, c = (1 − α_f)/(1 − α_m),
//! β′ = h²βc, γ′ = hγc, the step's update formulas (see
//! [`crate::integrate::generalized_alpha`]) are linear:
//!
//! Q_{n+1} = P_Q·x_n + β′·Q̈_{n+1}, Q̇_{n+1} = P_V·x_n + γ′·Q̈_{n+1},
//! a_{n+1} = c·Q̈_{n+1} + (α_f·Q̈_n − α_m·a_n)/(1 − α_m),
//!
//! and Q̈_{n+1} solves r(Q_{n+1}, Q̇_{n+1}, Q̈_{n+1}, F) = 0 on the free rows (paper eq. 2).
//! By the implicit-function theorem at the converged step,
//!
//! S·dQ̈_{n+1} = −(R_Q·P_Q + R_V·P_V)·dx_n + E·dF, S = M + γ′·R_V + β′·R_Q,
//!
//! with R_Q = ∂r/∂Q, R_V = ∂r/∂Q̇ and ∂r/∂Q̈ = M(Q) from [`Model::residual_tangent`] and E
//! the joint rows (r = … − F). This gives the step's
//! transition A and input B, dx_{n+1} = A·dx_n + B·dF. A grid step's map (Φ_j, B_j) of its K
//! substeps is chained by applying these formulas to the 2u + 2 columns of \[Φ | B\]
//! ([`grid_step_map`]), never forming a substep's 4u × 4u matrix: the inputs are the grid
//! point's (Q, Q̇) and the held force, since each grid step starts with a restart of the
//! accelerations. The residual Jacobians may be reused over a block of substeps (its
//! `refresh`).
//!
//! # Hub events (P joint 2)
//! A capture or release between two accepted steps (the recorded input differs from the last
//! output) is linearized as: Q, Q̇ of the coordinates free after the event pass through, the
//! others are zero; Q̈ = a are the restart's consistent accelerations,
//! M·dQ̈ = E·dF − R_Q·dQ − R_V·dQ̇; before it, the event time's dependence on the state (the
//! saltation term, `event_time_correction`: dτ = −dq2/q̇2 moves the switch from the pre- to
//! the post-event dynamics, (Q̈⁻ − Q̈⁺)·dτ on the Q̇ rows). Without that term the map of a step
//! with a capture was wrong by the size of its d2 and force columns (PP, `tests/inverse/horizon.rs`),
//! and the horizon solver stalled on PP at 40 substeps. A jump of the held force (the exact
//! hold's restart: Q, Q̇ and the free set unchanged) is a restart with no event time.

use crate::dynamics::tangent::Tangent;
use crate::integrate::generalized_alpha::GeneralizedAlpha;
use crate::integrate::{Counters, State, StepContext, StepError, Stepper};
use crate::model::Model;
use nalgebra::DMatrix;

/// One integrator step the simulator accepted.
#[derive(Clone, Debug)]
pub struct Call {
    /// The state it started from.
    pub input: State,
    /// The state it reached.
    pub output: State,
    /// Its step \[s\].
    pub h: f64,
    /// Its free coordinates (0-based, ascending).
    pub free: Vec<usize>,
    /// The joint force it held \[N or N·m\].
    pub f: [f64; 2],
}

/// A generalized-α stepper that records the steps the simulator keeps.
pub struct Recorder<'a> {
    /// The stepper.
    pub inner: &'a mut GeneralizedAlpha,
    /// The accepted steps so far (drained by the caller).
    pub calls: Vec<Call>,
    /// Whether to record.
    pub on: bool,
}

impl Stepper for Recorder<'_> {
    fn step(
        &mut self,
        model: &Model,
        s: &State,
        h: f64,
        ctx: &StepContext,
    ) -> Result<State, StepError> {
        let out = self.inner.step(model, s, h, ctx)?;
        if self.on {
            let call = Call {
                input: s.clone(),
                output: out.clone(),
                h,
                free: ctx.free.to_vec(),
                f: (ctx.force)(s.t + h),
            };
            match self.calls.last_mut() {
                Some(last) if last.input == *s => *last = call,
                _ => self.calls.push(call),
            }
        }
        Ok(out)
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn joint_rows(&self) -> Option<[f64; 2]> {
        self.inner.joint_rows()
    }
    fn counters(&self) -> Counters {
        self.inner.counters()
    }
    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

/// The coordinates the sensitivity state carries (the union of the free sets of a run) and
/// where each sits: the state vector is (Q, Q̇, Q̈, a) on them, of size 4·u.
#[derive(Clone, Debug)]
pub struct Space {
    /// Global 0-based indices, ascending.
    pub coords: Vec<usize>,
    /// Global index → local position.
    pub pos: Vec<Option<usize>>,
}

impl Space {
    /// The space of `coords` among `n` coordinates.
    pub fn new(coords: Vec<usize>, n: usize) -> Space {
        let mut pos = vec![None; n];
        for (p, &c) in coords.iter().enumerate() {
            pos[c] = Some(p);
        }
        Space { coords, pos }
    }
    /// u.
    pub fn len(&self) -> usize {
        self.coords.len()
    }
    /// Whether it has no coordinate.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }
    /// Size of the integrator's state vector (Q, Q̇, Q̈, a), 4·u.
    pub fn dim(&self) -> usize {
        4 * self.coords.len()
    }
    /// Size of the grid-point state (Q, Q̇) the grid step maps act on, 2·u (see
    /// [`grid_step_map`]).
    pub fn grid_dim(&self) -> usize {
        2 * self.coords.len()
    }
}

/// M, R_Q = ∂r/∂Q and R_V = ∂r/∂Q̇ on the free rows and columns at `st` (the joint forces
/// drop out of the derivatives), from one evaluation of the residual's tangent
/// ([`Model::residual_tangent`]).
fn derivatives(
    model: &Model,
    st: &State,
    free: &[usize],
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut t = Tangent::zeros(model.dofs());
    model.residual_tangent(&st.q, &st.v, &st.acc, &mut t);
    let nf = free.len();
    let pick = |full: &DMatrix<f64>| DMatrix::from_fn(nf, nf, |r, c| full[(free[r], free[c])]);
    (pick(&t.mass), pick(&t.rq), pick(&t.rv))
}

/// The force columns E: 1 on the free joint rows.
fn force_columns(rhs: &mut DMatrix<f64>, free: &[usize], col0: usize) {
    for k in 0..2 {
        if let Some(r) = free.iter().position(|&i| i == k) {
            rhs[(r, col0 + k)] = 1.0;
        }
    }
}

/// (A, B) of a hub event: the restart at the post-event state `post` with free set `free`
/// (see the module docs; the event time's term is applied before it, by `grid_step_map`, with
/// `event_time_correction`).
pub fn event_map(
    model: &Model,
    post: &State,
    free: &[usize],
    space: &Space,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let u = space.len();
    let (m, rq, rv) = derivatives(model, post, free);
    let nf = free.len();
    let mut rhs = DMatrix::zeros(nf, 4 * u + 2);
    for (cj, &j) in free.iter().enumerate() {
        let pj = space.pos[j]?;
        for r in 0..nf {
            rhs[(r, pj)] = -rq[(r, cj)];
            rhs[(r, u + pj)] = -rv[(r, cj)];
        }
    }
    force_columns(&mut rhs, free, 4 * u);
    let hm = m.lu().solve(&rhs)?;
    let mut a = DMatrix::zeros(4 * u, 4 * u);
    let mut bm = DMatrix::zeros(4 * u, 2);
    for (ri, &i) in free.iter().enumerate() {
        let pi = space.pos[i]?;
        a[(pi, pi)] = 1.0;
        a[(u + pi, u + pi)] = 1.0;
        for row in [2 * u + pi, 3 * u + pi] {
            for col in 0..4 * u {
                a[(row, col)] = hm[(ri, col)];
            }
            for k in 0..2 {
                bm[(row, k)] = hm[(ri, 4 * u + k)];
            }
        }
    }
    Some((a, bm))
}

/// ∂χ/∂Q on the space's coordinates, 2×u: num-dual through the kinematics for q1, q2 and
/// the tip deflection u_{2n+1} (exact: χ is linear in it); with geometric stiffening the
/// columns of the elastic coordinates (on which the foreshortening depends) come from central
/// differences of [`Model::tip`] instead (an algebraic function; step [`TIP_FD_STEP`]).
pub fn tip_jacobian(model: &Model, q: &[f64], space: &Space) -> DMatrix<f64> {
    use crate::ad::{partial, seed};
    let g = &model.geometry;
    let u = space.len();
    let mut out = DMatrix::zeros(2, u);
    let ne = model.elements;
    let wi = 2 * ne + 2;
    let w0 = if ne == 0 { 0.0 } else { q[wi] };
    let q1 = seed::<3, f64>(q[0], 0);
    let q2 = seed::<3, f64>(q[1], 1);
    let w = seed::<3, f64>(w0, 2);
    let f = g.link2_frame(q1, q2);
    let short = model.foreshortening_at(q, ne, model.element_length());
    let tip = f.to_base(g.abscissa(q2, g.l2) - short, w);
    for r in 0..2 {
        for (k, gi) in [(0, 0), (1, 1), (2, wi)] {
            if k == 2 && ne == 0 {
                continue;
            }
            if let Some(p) = space.pos[gi] {
                out[(r, p)] = partial(&tip[r], k);
            }
        }
    }
    if model.geometric_stiffening() && ne > 0 {
        let mut qq = q.to_vec();
        for j in 2..model.dofs() {
            let Some(p) = space.pos[j] else { continue };
            let x = qq[j];
            qq[j] = x + TIP_FD_STEP;
            let a = model.tip(&qq);
            qq[j] = x - TIP_FD_STEP;
            let b = model.tip(&qq);
            qq[j] = x;
            for r in 0..2 {
                out[(r, p)] = (a[r] - b[r]) / (2.0 * TIP_FD_STEP);
            }
        }
    }
    out
}

/// Central-difference step for the foreshortening part of the tip Jacobian \[rad\]: 1e-6,
/// about ε^(1/3) for a term quadratic in the slopes (error ~1e-12 relative).
pub const TIP_FD_STEP: f64 = 1e-6;

/// The derivatives one or more substeps are linearized with, on the free set at one state:
/// G_Q = S⁻¹·R_Q, G_V = S⁻¹·R_V and G_E = S⁻¹·E for S = M + γ′·R_V + β′·R_Q at the step h
/// (so that a substep costs two small products and no triangular solves).
struct Linearization {
    free: Vec<usize>,
    /// The position of each free coordinate in the space.
    pos: Vec<usize>,
    h: f64,
    gq: DMatrix<f64>,
    gv: DMatrix<f64>,
    ge: DMatrix<f64>,
}

impl Linearization {
    /// `None` if S is singular or a free coordinate is outside `space`.
    fn at(
        model: &Model,
        coefficients: [f64; 4],
        space: &Space,
        st: &State,
        free: &[usize],
        h: f64,
    ) -> Option<Self> {
        let pos = free.iter().map(|&i| space.pos[i]).collect::<Option<_>>()?;
        let [am, af, g, b] = coefficients;
        let c = (1.0 - af) / (1.0 - am);
        let (m, rq, rv) = derivatives(model, st, free);
        let s = (&m + &rv * (h * g * c) + &rq * (h * h * b * c)).lu();
        let mut e = DMatrix::zeros(free.len(), 2);
        force_columns(&mut e, free, 0);
        Some(Linearization {
            free: free.to_vec(),
            pos,
            h,
            gq: s.solve(&rq)?,
            gv: s.solve(&rv)?,
            ge: s.solve(&e)?,
        })
    }
}

/// Scratch matrices of [`apply_step`] (nf × columns each), kept across the substeps of a grid
/// step so that a substep allocates nothing.
struct Workspace {
    pq: DMatrix<f64>,
    pv: DMatrix<f64>,
    xa: DMatrix<f64>,
    xal: DMatrix<f64>,
    z: DMatrix<f64>,
}

impl Workspace {
    fn new() -> Workspace {
        let e = || DMatrix::zeros(0, 0);
        Workspace {
            pq: e(),
            pv: e(),
            xa: e(),
            xal: e(),
            z: e(),
        }
    }

    /// Gives every matrix the shape nf × cols (contents unspecified: `apply_step` writes
    /// every entry before reading it).
    fn shape(&mut self, nf: usize, cols: usize) {
        for m in [
            &mut self.pq,
            &mut self.pv,
            &mut self.xa,
            &mut self.xal,
            &mut self.z,
        ] {
            if m.shape() != (nf, cols) {
                *m = DMatrix::zeros(nf, cols);
            }
        }
    }
}

/// Applies one accepted generalized-α step's linearization to the columns of
/// X = \[A_g | B_g\] (4u × (4u + 2), the grid step's map so far; the last two columns carry
/// the held force's input, which enters every substep through E), without forming the step's
/// own 4u × 4u matrix: with the predictors P_Q·X = X_Q + h·X_V + k_qa·X_Q̈ + k_qα·X_a and
/// P_V·X = X_V + k_va·X_Q̈ + k_vα·X_a on the free rows,
///
/// Z = G_E − G_Q·P_Q·X − G_V·P_V·X (= S⁻¹·(E − R_Q·P_Q·X − R_V·P_V·X)), X′_Q = P_Q·X + β′·Z, X′_V = P_V·X + γ′·Z, X′_Q̈ = Z,
/// X′_a = c·Z + (α_f·X_Q̈ − α_m·X_a)/(1 − α_m),
///
/// and zero on the coordinates the step holds fixed. Cost O(u²·(4u + 2)). `None` if S is
/// singular.
fn apply_step(
    coefficients: [f64; 4],
    lin: &Linearization,
    space: &Space,
    x: &mut DMatrix<f64>,
    work: &mut Workspace,
) -> Option<()> {
    let [am, af, g, b] = coefficients;
    let h = lin.h;
    let u = space.len();
    let cols = x.ncols();
    let c = (1.0 - af) / (1.0 - am);
    let (bp, gp) = (h * h * b * c, h * g * c);
    let kq_acc = h * h * b * af / (1.0 - am);
    let kv_acc = h * g * af / (1.0 - am);
    let kq_a = h * h * (0.5 - b) - h * h * b * am / (1.0 - am);
    let kv_a = h * (1.0 - g) - h * g * am / (1.0 - am);
    let pos = &lin.pos;
    let nf = pos.len();
    work.shape(nf, cols);
    let Workspace { pq, pv, xa, xal, z } = work;
    for (r, &p) in pos.iter().enumerate() {
        for col in 0..cols {
            let (q0, v0, a0, al0) = (
                x[(p, col)],
                x[(u + p, col)],
                x[(2 * u + p, col)],
                x[(3 * u + p, col)],
            );
            pq[(r, col)] = q0 + h * v0 + kq_acc * a0 + kq_a * al0;
            pv[(r, col)] = v0 + kv_acc * a0 + kv_a * al0;
            xa[(r, col)] = a0;
            xal[(r, col)] = al0;
        }
    }
    // Z = −G_Q·P_Q·X − G_V·P_V·X, then + G_E on the force columns.
    z.gemm(-1.0, &lin.gq, pq, 0.0);
    z.gemm(-1.0, &lin.gv, pv, 1.0);
    let mut zb = z.columns_mut(cols - 2, 2);
    zb += &lin.ge;
    x.fill(0.0);
    for (r, &p) in pos.iter().enumerate() {
        for col in 0..cols {
            let zz = z[(r, col)];
            x[(p, col)] = pq[(r, col)] + bp * zz;
            x[(u + p, col)] = pv[(r, col)] + gp * zz;
            x[(2 * u + p, col)] = zz;
            x[(3 * u + p, col)] = c * zz + (af * xa[(r, col)] - am * xal[(r, col)]) / (1.0 - am);
        }
    }
    Some(())
}

/// Whether the restart from `pre` (free set `pre_free`, if known) to `post` is a hub event (a
/// capture zeroes a node's displacements and rates; a release frees a node) rather than the
/// restart of the accelerations at a jump of the held force (Q and Q̇ unchanged, same free set).
fn is_hub_event(
    pre: &State,
    pre_free: Option<&[usize]>,
    post: &State,
    post_free: &[usize],
) -> bool {
    pre.q != post.q || pre.v != post.v || pre_free.is_some_and(|f| f != post_free)
}

/// The event-time part of a hub event's linearization (the saltation term), applied to the
/// chained map `x` at the event: the event happens when d2 = q2 reaches a node's position, so a
/// deviation dq2 at the event moves its time by dτ = −dq2 / q̇2; the arm then runs under the
/// post-event dynamics dτ longer (or shorter) than the nominal run, which changes the
/// post-event state at a fixed time by (R·f⁻ − f⁺)·dτ, f = (Q̇, Q̈) the state's rate before and
/// after the event and R the reset (the captured node's coordinates zeroed). On the Q rows the
/// two rates are equal (Q̇ passes through, the captured node's is zero on both sides), so the
/// term is (Q̈⁻ − Q̈⁺)·dτ on the Q̇ rows of the coordinates free after the event. Skipped at a
/// grazing event (|q̇2| ≤ 1e-12 m/s), where the event time is not differentiable.
fn event_time_correction(
    space: &Space,
    pre: &State,
    post: &State,
    post_free: &[usize],
    x: &mut DMatrix<f64>,
) {
    let v2 = pre.v[1];
    let Some(p2) = space.pos[1] else { return };
    if v2.abs() <= 1e-12 {
        return;
    }
    let u = space.len();
    let dtau = x.row(p2) * (-1.0 / v2);
    for &c in post_free {
        let Some(p) = space.pos[c] else { continue };
        let jump = pre.acc[c] - post.acc[c];
        if jump != 0.0 {
            let mut row = x.row_mut(u + p);
            row += &dtau * jump;
        }
    }
}

/// Whether two substeps are the same step up to the rounding of their end times (the
/// substep times t_{i−1} + k·Δt/K give steps that differ in the last bits).
fn same_step(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// X = \[A_g | B_g\] ← \[a·A_g | a·B_g + b\]: a map (a, b) of the integrator's state (a
/// restart) applied after the grid step's map so far (its last two columns the force's).
fn affine(x: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    let cols = x.ncols();
    let mut y = a * &*x;
    let mut yb = y.columns_mut(cols - 2, 2);
    yb += b;
    *x = y;
}

/// The linearized map (A, B) of one grid step under a held force, on the grid-point state
/// (Q, Q̇) of the space (2u × 2u and 2u × 2): the recorded steps `calls` from `x0` to `end`
/// chained (the formulas of `apply_step` on \[A | B\]), with a restart map wherever a recorded
/// input differs from the state reached before it, and at the end if `end` differs from the
/// last output (`end_free`: the free set after it). `None` if a step's matrix is singular.
///
/// A trial always restarts the accelerations at its start under its new held force
/// ([`crate::simulate::Simulation::trial`]: Q̈ = a = the consistent accelerations of
/// (Q, Q̇, F)), so the Q̈ and a that `x0` carries do not enter the step: the map starts from
/// \[I; 0\] on (Q, Q̇) with that restart (applied even when it leaves the state unchanged to
/// the last bit), carries the 2u + 2 columns through the substeps on the integrator's whole
/// state (Q, Q̇, Q̈, a), and keeps the (Q, Q̇) rows at the end. The grid steps' Riccati
/// recursion then runs on 2u + 2 instead of 4u + 2 (an eighth of the work); the reduction
/// is exact (`tests/inverse/horizon.rs` checks that perturbing Q̈ or a leaves the step unchanged).
///
/// `refresh` ≥ 1: the residual Jacobians R_Q, R_V (and M) are evaluated afresh every
/// `refresh` substeps, at the end state of the middle substep of each block, and reused
/// within it (also whenever the free set and h stay the same). `refresh = 1` is the exact
/// linearization of the simulator's step; a larger one an approximation whose relative
/// error is of the order of the state's change over the block (the Gauss–Newton iteration
/// then becomes an inexact Newton; the cost is always the real simulator's).
#[allow(clippy::too_many_arguments)]
pub fn grid_step_map(
    model: &Model,
    coefficients: [f64; 4],
    space: &Space,
    x0: &State,
    calls: &[Call],
    end: &State,
    end_free: &[usize],
    refresh: usize,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let refresh = refresh.max(1);
    let (d, g) = (space.dim(), space.grid_dim());
    let mut x = DMatrix::<f64>::zeros(d, g + 2);
    x.view_mut((0, 0), (g, g)).fill_with_identity();
    let restart = |x: &mut DMatrix<f64>, pre, pre_free, post: &State, post_free: &[usize]| {
        restart(model, space, x, (pre, pre_free), (post, post_free))
    };
    let mut current = x0;
    let mut current_free: Option<&[usize]> = None;
    let mut lin: Option<Linearization> = None;
    let mut work = Workspace::new();
    // Whether a substep can share the linearization `l` (same free set and step).
    let shares = |l: &Linearization, c: &Call| l.free == c.free && same_step(l.h, c.h);
    for (k, call) in calls.iter().enumerate() {
        if k == 0 || call.input != *current {
            restart(&mut x, current, current_free, &call.input, &call.free)?;
        }
        let stale = lin
            .as_ref()
            .is_none_or(|l| k % refresh == 0 || !shares(l, call));
        if stale {
            let at = if refresh == 1 {
                &call.output
            } else {
                &calls[(k + refresh / 2).min(calls.len() - 1)].output
            };
            lin = Some(Linearization::at(
                model,
                coefficients,
                space,
                at,
                &call.free,
                call.h,
            )?);
        }
        apply_step(coefficients, lin.as_ref()?, space, &mut x, &mut work)?;
        current = &call.output;
        current_free = Some(&call.free);
    }
    if *end != *current {
        restart(&mut x, current, current_free, end, end_free)?;
    }
    Some((
        x.view((0, 0), (g, g)).into_owned(),
        x.view((0, g), (g, 2)).into_owned(),
    ))
}

/// Applies to `x` the restart from `pre` = (state, free set) to `post` = (state, free set):
/// the event time's term if it is a hub event, then the restart's map. `None` if the
/// restart's matrix is singular.
fn restart(
    model: &Model,
    space: &Space,
    x: &mut DMatrix<f64>,
    pre: (&State, Option<&[usize]>),
    post: (&State, &[usize]),
) -> Option<()> {
    let ((pre, pre_free), (post, post_free)) = (pre, post);
    if is_hub_event(pre, pre_free, post, post_free) {
        event_time_correction(space, pre, post, post_free, x);
    }
    let (a, b) = event_map(model, post, post_free, space)?;
    affine(x, &a, &b);
    Some(())
}

/// The longest time \[s\] over which the linearization reuses one evaluation of the residual
/// Jacobians R_Q, R_V ([`grid_step_map`]'s `refresh` = [`refresh_substeps`]): 1 ms.
/// Each evaluation is reused over its block of substeps, an approximation of relative size the
/// state's change over the block that leaves the Gauss–Newton iteration inexact but the cost
/// exact — and the iteration is sensitive to it. Chosen by the max tip error and self-check on
/// C_PR, C_PR undamped and C_PR with n = 8 at K = 40: the cheapest interval that held all three
/// within 10 mm (longer ones stop early on the inexact model or stall on integration error;
/// the exact linearization costs more), the figures not monotone in the
/// interval (a nonconvex problem stopped at its cap) and moving with the rounding on C_PR
/// (measured in docs/horizon.md). A time, not a count per grid step, so that a coarser grid
/// (m = 100: 40 ms steps) is linearized as finely.
pub const LINEARIZATION_INTERVAL: f64 = 1e-3;

/// Substeps per evaluation of R_Q, R_V for `substeps` substeps per grid step of `dt` \[s\]:
/// the most whose span stays within [`LINEARIZATION_INTERVAL`], at least 1.
pub fn refresh_substeps(dt: f64, substeps: usize) -> usize {
    let h = dt / substeps.max(1) as f64;
    if h.is_nan() || h <= 0.0 {
        return 1;
    }
    ((LINEARIZATION_INTERVAL / h) * (1.0 + 1e-9))
        .floor()
        .clamp(1.0, 1e6) as usize
}
