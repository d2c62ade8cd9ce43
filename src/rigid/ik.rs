//! Closed-form rigid inverse kinematics and the joint rates from the tip Jacobian.
//!
//! Rigid tip χ(q) = O1(q1) + a·e(φ) with a = L2 (R joint 2) or d2 (P joint 2):
//! - RR: cos θ2 = (|χ|² − L1² − L2²)/(2L1L2), θ2 = ±acos (branch), θ1 = atan2(y, x) −
//!   atan2(L2 sin θ2, L1 + L2 cos θ2);
//! - PR: cos(α0+θ2) = (x − L1 cos α0)/L2, sin(α0+θ2) = ±√(1 − cos²) (branch),
//!   d1 = y − L1 sin α0 − L2 sin(α0+θ2);
//! - RP: d2 = −L1 cos β0 + √(|χ|² − L1² sin²β0) (must be ≥ 0), θ1 = atan2(y, x) −
//!   atan2(d2 sin β0, L1 + d2 cos β0);
//! - PP: d2 = (x − L1 cos α0)/cos(α0+β0), d1 = y − L1 sin α0 − d2 sin(α0+β0).
//!
//! Rates: q̇ = J⁻¹χ̇ and q̈ = J⁻¹(χ̈ − J̇q̇), J = ∂χ/∂q by num-dual dual vectors and J̇q̇ the
//! num-dual second derivative of χ along q̇ — no finite differences.

use crate::ad::{partial, seed};
use crate::expr::{EvalError, Plain, Short};
use crate::kinematics::Geometry;
use crate::robot::{Branch, Configuration, JointKind};
use num_dual::Dual2_64;

/// Relative slack for workspace bounds (|cos| ≤ 1, 0 ≤ d2 ≤ L2): rounding in the closed forms is
/// a few ulps of the lengths involved; 1e-10 accepts that and nothing physical.
pub const BOUND_SLACK: f64 = 1e-10;

/// |det J| below this fraction of the product of its column norms is a singular pose (RR
/// stretched or folded, PR with link 2 along X, RP with d2 = −L1·cos β0, PP with cos(α0+β0) = 0):
/// the rates would be amplified by more than 10⁶. The closed forms resolve such poses no better
/// than √(2ε) ≈ 1.5e-8 (acos near ±1), so a smaller threshold could not tell a singular pose
/// from a regular one.
pub const SINGULAR_TOL: f64 = 1e-6;

/// The smallest singular value of the scaled joint Jacobian (each R-joint column ∂χ/∂θ \[m/rad\]
/// divided by the reach L1 + L2 \[m\], each P-joint column ∂χ/∂d dimensionless) below this is a
/// singular pose even where [`SINGULAR_TOL`]'s angle test passes: a column that vanishes, as
/// ∂χ/∂θ1 = (−y, x) does with the tip on the axis of an R joint 1 (an RR arm with L1 = L2
/// folded onto its base). The rates q̇ = J⁻¹χ̇ are then amplified by more than 10⁶ per unit
/// reach and q̈ (through J̇q̇) by 10¹²; the same √(2ε) resolution of the closed forms as for
/// [`SINGULAR_TOL`] puts the threshold well above rounding.
pub const SINGULAR_REACH_TOL: f64 = 1e-6;

/// Errors of the rigid inverse kinematics, each naming the time and the point.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// The point is outside the workspace.
    // Full-precision numbers ([`Plain`]): the text is pinned by the golden snapshot of
    // `golden/scenes/extreme/outside.toml`.
    #[error("t = {t} s: point ({x}, {y}) m is outside the workspace: {reason}", t = Plain(*t), x = Plain(*x), y = Plain(*y))]
    OutsideWorkspace {
        /// Time \[s\].
        t: f64,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
        /// Why.
        reason: String,
    },
    /// The tip Jacobian is singular there.
    #[error(
        "t = {t} s: point ({x}, {y}) m is a singular pose ({reason}); joint rates are undefined",
        t = Short(*t), x = Short(*x), y = Short(*y)
    )]
    Singular {
        /// Time \[s\].
        t: f64,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
        /// Which singularity.
        reason: String,
    },
    /// The trajectory gave a non-finite point.
    #[error("t = {t} s: the trajectory is not finite there ({x}, {y})", t = Short(*t), x = Short(*x), y = Short(*y))]
    NonFinite {
        /// Time \[s\].
        t: f64,
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// The tip velocity or acceleration handed to [`joint_state`] is not finite.
    #[error(
        "t = {t} s: point ({x}, {y}) m: the path's velocity ({vx}, {vy}) m/s or acceleration ({ax}, {ay}) m/s² is not finite there",
        t = Short(*t), x = Short(*x), y = Short(*y), vx = Short(v[0]), vy = Short(v[1]),
        ax = Short(a[0]), ay = Short(a[1])
    )]
    NonFiniteRates {
        /// Time \[s\].
        t: f64,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
        /// χ̇ \[m/s\].
        v: [f64; 2],
        /// χ̈ \[m/s²\].
        a: [f64; 2],
    },
    /// A path expression is not finite at a time where the path is sampled.
    #[error(transparent)]
    Path(#[from] EvalError),
    /// Between two grid samples the joint coordinates change by much more than their rates at
    /// both ends allow: the path crosses a singular pose between them, and the closed-form IK
    /// has changed branch there (see [`super::inverse::JUMP_TOL`]).
    #[error(
        "t = {t0} s to {t1} s: from point ({x0}, {y0}) m to ({x1}, {y1}) m joint {joint} changes by {dq} {unit} where its rates at both ends predict {predicted} {unit}: the path passes a singular pose between these grid times and the inverse kinematics changes branch there",
        t0 = Short(*t0), t1 = Short(*t1), x0 = Short(p0[0]), y0 = Short(p0[1]),
        x1 = Short(p1[0]), y1 = Short(p1[1]), dq = Short(*dq), predicted = Short(*predicted)
    )]
    BranchChange {
        /// Start of the grid step \[s\].
        t0: f64,
        /// End of the grid step \[s\].
        t1: f64,
        /// The tip at `t0` \[m\].
        p0: [f64; 2],
        /// The tip at `t1` \[m\].
        p1: [f64; 2],
        /// Which joint (1 or 2).
        joint: usize,
        /// Its change over the step \[m or rad\].
        dq: f64,
        /// The change its rates and accelerations at both ends predict \[m or rad\].
        predicted: f64,
        /// The unit of `dq` and `predicted`: "rad" or "m".
        unit: &'static str,
    },
}

/// Joint positions, rates and accelerations \[m or rad, /s, /s²\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// (q1, q2).
    pub q: [f64; 2],
    /// (q̇1, q̇2).
    pub qd: [f64; 2],
    /// (q̈1, q̈2).
    pub qdd: [f64; 2],
}

/// The joint coordinates that put the rigid tip at `p` \[m\] (time `t` \[s\] is for messages only).
pub fn inverse_kinematics(
    geo: &Geometry,
    branch: Branch,
    t: f64,
    p: [f64; 2],
) -> Result<[f64; 2], IkError> {
    let [x, y] = p;
    if !(x.is_finite() && y.is_finite()) {
        return Err(IkError::NonFinite { t, x, y });
    }
    let outside = |reason: String| IkError::OutsideWorkspace { t, x, y, reason };
    let sign = match branch {
        Branch::Positive => 1.0,
        Branch::Negative => -1.0,
    };
    let (l1, l2) = (geo.l1, geo.l2);
    let r2 = x * x + y * y;
    let q = match geo.configuration {
        Configuration::RR => {
            let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
            if c2.abs() > 1.0 + BOUND_SLACK {
                return Err(outside(format!(
                    "|χ| = {} m is not within [|L1 − L2|, L1 + L2] = [{}, {}] m",
                    Plain(r2.sqrt()),
                    Plain((l1 - l2).abs()),
                    Plain(l1 + l2)
                )));
            }
            let th2 = sign * c2.clamp(-1.0, 1.0).acos();
            let th1 = y.atan2(x) - (l2 * th2.sin()).atan2(l1 + l2 * th2.cos());
            [th1, th2]
        }
        Configuration::PR => {
            let (sa, ca) = geo.alpha0.sin_cos();
            let c = (x - l1 * ca) / l2;
            if c.abs() > 1.0 + BOUND_SLACK {
                return Err(outside(format!(
                    "|x − L1 cos α0| = {} m exceeds L2 = {} m",
                    Plain((x - l1 * ca).abs()),
                    Plain(l2)
                )));
            }
            let c = c.clamp(-1.0, 1.0);
            let s = sign * (1.0 - c * c).sqrt();
            [y - l1 * sa - l2 * s, s.atan2(c) - geo.alpha0]
        }
        Configuration::RP => {
            let (sb, cb) = geo.beta0.sin_cos();
            let disc = r2 - l1 * l1 * sb * sb;
            if disc < 0.0 {
                return Err(outside(format!(
                    "|χ| = {} m is below L1·|sin β0| = {} m",
                    Plain(r2.sqrt()),
                    Plain(l1 * sb.abs())
                )));
            }
            let d2 = -l1 * cb + disc.sqrt();
            check_d2(d2, l2, t, x, y)?;
            let th1 = y.atan2(x) - (d2 * sb).atan2(l1 + d2 * cb);
            [th1, d2.clamp(0.0, l2)]
        }
        Configuration::PP => {
            let (sa, ca) = geo.alpha0.sin_cos();
            let (sab, cab) = (geo.alpha0 + geo.beta0).sin_cos();
            if cab.abs() <= SINGULAR_TOL {
                return Err(IkError::Singular {
                    t,
                    x,
                    y,
                    reason: "cos(α0 + β0) = 0: both joints slide along Y".into(),
                });
            }
            let d2 = (x - l1 * ca) / cab;
            check_d2(d2, l2, t, x, y)?;
            let d2 = d2.clamp(0.0, l2);
            [y - l1 * sa - d2 * sab, d2]
        }
    };
    Ok(q)
}

fn check_d2(d2: f64, l2: f64, t: f64, x: f64, y: f64) -> Result<(), IkError> {
    let slack = BOUND_SLACK * l2;
    if d2 < -slack || d2 > l2 + slack {
        return Err(IkError::OutsideWorkspace {
            t,
            x,
            y,
            reason: format!(
                "it needs d2 = {} m, outside [0, L2 = {}] m",
                Plain(d2),
                Plain(l2)
            ),
        });
    }
    Ok(())
}

/// q, q̇, q̈ for the tip at `p` with velocity `v` and acceleration `a` \[m, m/s, m/s²\].
///
/// # Errors
/// [`IkError`] naming the time `t` \[s\] and the point: outside the workspace, a singular pose
/// ([`SINGULAR_TOL`], [`SINGULAR_REACH_TOL`]), or a non-finite `p`, `v` or `a`.
pub fn joint_state(
    geo: &Geometry,
    branch: Branch,
    t: f64,
    [p, v, a]: [[f64; 2]; 3],
) -> Result<JointState, IkError> {
    let q = inverse_kinematics(geo, branch, t, p)?;
    if !v.iter().chain(&a).all(|x| x.is_finite()) {
        return Err(IkError::NonFiniteRates {
            t,
            x: p[0],
            y: p[1],
            v,
            a,
        });
    }
    let tip = geo.rigid_tip(seed::<2, _>(q[0], 0), seed::<2, _>(q[1], 1));
    let j = [
        [partial(&tip[0], 0), partial(&tip[0], 1)],
        [partial(&tip[1], 0), partial(&tip[1], 1)],
    ];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let cols = (j[0][0].hypot(j[1][0])) * (j[0][1].hypot(j[1][1]));
    if det.abs() <= SINGULAR_TOL * cols || !det.is_finite() {
        return Err(IkError::Singular {
            t,
            x: p[0],
            y: p[1],
            reason: format!("det J = {det:e}"),
        });
    }
    let sigma = scaled_smallest_singular_value(geo, &j);
    if sigma <= SINGULAR_REACH_TOL {
        return Err(IkError::Singular {
            t,
            x: p[0],
            y: p[1],
            reason: format!(
                "the smallest singular value of J, relative to the reach L1 + L2, is {:.3e}",
                sigma
            ),
        });
    }
    let solve = |b: [f64; 2]| {
        [
            (j[1][1] * b[0] - j[0][1] * b[1]) / det,
            (j[0][0] * b[1] - j[1][0] * b[0]) / det,
        ]
    };
    let qd = solve(v);
    let acc = geo.rigid_tip(
        Dual2_64::new(q[0], qd[0], 0.0),
        Dual2_64::new(q[1], qd[1], 0.0),
    );
    let qdd = solve([a[0] - acc[0].v2, a[1] - acc[1].v2]);
    Ok(JointState { q, qd, qdd })
}

/// σ_min of the 2×2 tip Jacobian `j` (`j[r][c]` = ∂χ_r/∂q_c) with its R-joint columns divided
/// by the reach L1 + L2 \[m\] (dimensionless): σ_min = |det| / σ_max with
/// σ_max² = (‖J‖²_F + √(‖J‖⁴_F − 4 det²)) / 2, which has no cancellation.
fn scaled_smallest_singular_value(geo: &Geometry, j: &[[f64; 2]; 2]) -> f64 {
    let reach = geo.l1 + geo.l2;
    let revolute = [
        geo.configuration.joint1() == JointKind::Revolute,
        geo.configuration.joint2() == JointKind::Revolute,
    ];
    let s: [[f64; 2]; 2] = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            if revolute[c] {
                j[r][c] / reach
            } else {
                j[r][c]
            }
        })
    });
    let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    let frob2 = s.iter().flatten().map(|x| x * x).sum::<f64>();
    let disc = (frob2 * frob2 - 4.0 * det * det).max(0.0);
    let smax = ((frob2 + disc.sqrt()) / 2.0).sqrt();
    if smax > 0.0 { det.abs() / smax } else { 0.0 }
}
