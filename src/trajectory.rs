//! The desired tip path χ(t) of an inverse solve (`[trajectory]`, SPEC §3) and the joint drive
//! of a forward simulation (`[drive]`).
//!
//! Both are functions of time that are evaluated generically over num-dual's [`DualNum`], so
//! velocities and accelerations come by automatic differentiation.

use std::fmt;

use num_dual::{Dual2, DualNum};

use crate::expr::{EvalError, Expr};

/// (χ \[m\], χ̇ \[m/s\], χ̈ \[m/s²\]) at one time.
pub type PathDerivatives = ([f64; 2], [f64; 2], [f64; 2]);

/// The desired tip path χ(t) in the base frame XOY.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Trajectory {
    /// χ(t) = (cx + r·cos(ω·t + φ), cy + r·sin(ω·t + φ)).
    Circle {
        /// (cx, cy): centre of the circle \[m\]
        center: [f64; 2],
        /// r: radius \[m\], > 0
        radius: f64,
        /// ω: angular rate \[rad/s\]; negative runs clockwise
        omega: f64,
        /// φ: phase at t = 0 \[rad\]
        phase: f64,
    },
    /// χ(t) = (x(t), y(t)) given as expressions in t \[s\], giving metres.
    Expr {
        /// x(t) \[m\]
        #[serde(skip)]
        x: Expr,
        /// y(t) \[m\]
        #[serde(skip)]
        y: Expr,
        /// the source of x(t), as written in the scene
        #[serde(rename = "x")]
        x_src: String,
        /// the source of y(t), as written in the scene
        #[serde(rename = "y")]
        y_src: String,
    },
}

impl Trajectory {
    /// Builds an expression trajectory from its two sources.
    ///
    /// # Errors
    /// The [`ExprError`](crate::expr::ExprError) of the first source that does not parse, with
    /// `0` for x and `1` for y.
    pub fn from_exprs(
        x_src: &str,
        y_src: &str,
    ) -> Result<Trajectory, (usize, crate::expr::ExprError)> {
        let x = Expr::parse(x_src).map_err(|e| (0, e))?;
        let y = Expr::parse(y_src).map_err(|e| (1, e))?;
        Ok(Trajectory::Expr {
            x,
            y,
            x_src: x_src.to_string(),
            y_src: y_src.to_string(),
        })
    }

    /// The tip position χ(t) \[m\] at time `t` \[s\], in any num-dual scalar:
    /// χ(t) = (cx + r·cos(ω·t + φ), cy + r·sin(ω·t + φ)) for a circle, (x(t), y(t)) for
    /// expressions.
    pub fn position<D: DualNum<Primitive = f64> + Copy>(&self, t: D) -> [D; 2] {
        match self {
            Trajectory::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                let arg = t * *omega + *phase;
                [
                    arg.cos() * *radius + center[0],
                    arg.sin() * *radius + center[1],
                ]
            }
            Trajectory::Expr { x, y, .. } => [x.eval(t), y.eval(t)],
        }
    }

    /// (χ \[m\], χ̇ \[m/s\], χ̈ \[m/s²\]) at time `t` \[s\], by num-dual `Dual2` (no finite differences).
    pub fn derivatives(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        second_derivatives(t, |d| self.position(d))
    }

    /// [`Trajectory::derivatives`], or an [`EvalError`] naming the key (`trajectory.x` or
    /// `trajectory.y`; `trajectory (circle) x` or `y` for a circle), the expression and the time `t` \[s\] where
    /// a coordinate or one of its first two derivatives is not finite.
    pub fn checked_derivatives(&self, t: f64) -> Result<PathDerivatives, EvalError> {
        match self {
            Trajectory::Expr { x, y, .. } => {
                let (x0, x1, x2) = x.checked_derivatives("trajectory.x", t)?;
                let (y0, y1, y2) = y.checked_derivatives("trajectory.y", t)?;
                Ok(([x0, y0], [x1, y1], [x2, y2]))
            }
            Trajectory::Circle { .. } => {
                let (p, v, a) = self.derivatives(t);
                let bad = |k: usize| !(p[k].is_finite() && v[k].is_finite() && a[k].is_finite());
                match (0..2).find(|&k| bad(k)) {
                    None => Ok((p, v, a)),
                    Some(k) => Err(EvalError {
                        key: ["trajectory (circle) x", "trajectory (circle) y"][k],
                        expr: self.to_string(),
                        t,
                        value: p[k],
                        first: Some(v[k]),
                        second: Some(a[k]),
                    }),
                }
            }
        }
    }
}

impl fmt::Display for Trajectory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Trajectory::Circle {
                center,
                radius,
                omega,
                phase,
            } => write!(
                f,
                "circle: center ({}, {}) m, radius {radius} m, omega {omega} rad/s, phase {phase} rad",
                center[0], center[1]
            ),
            Trajectory::Expr { x_src, y_src, .. } => {
                write!(f, "expr: x(t) = {x_src} m, y(t) = {y_src} m")
            }
        }
    }
}

/// What drives the joints of a forward simulation (`[drive]`): either the generalized joint
/// forces or the joint motions, each as an expression in t \[s\]. The expressions keep their
/// source text ([`Expr::source`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Drive {
    /// Joint forces f1(t), f2(t): N for a prismatic joint, N·m for a revolute one.
    Forces {
        /// f1(t) [N or N·m]
        f1: Expr,
        /// f2(t) [N or N·m]
        f2: Expr,
    },
    /// Prescribed joint motions q1(t), q2(t): m for a prismatic joint, rad for a revolute one.
    Motion {
        /// q1(t) [m or rad]
        q1: Expr,
        /// q2(t) [m or rad]
        q2: Expr,
    },
}

impl Drive {
    /// The two expressions, joint 1 first.
    pub fn exprs(&self) -> [&Expr; 2] {
        match self {
            Drive::Forces { f1, f2 } => [f1, f2],
            Drive::Motion { q1, q2 } => [q1, q2],
        }
    }

    /// Whether the drive gives forces (rather than motions).
    pub fn is_forces(&self) -> bool {
        matches!(self, Drive::Forces { .. })
    }

    /// The two values at time `t` \[s\], in any num-dual scalar.
    pub fn values<D: DualNum<Primitive = f64> + Copy>(&self, t: D) -> [D; 2] {
        let [a, b] = self.exprs();
        [a.eval(t), b.eval(t)]
    }

    /// (value, first, second time derivative) of both members at time `t` \[s\], by num-dual.
    pub fn derivatives(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        second_derivatives(t, |d| self.values(d))
    }

    /// The scene keys of the two members, joint 1 first: `drive.f1`, `drive.f2` or `drive.q1`,
    /// `drive.q2`.
    pub fn keys(&self) -> [&'static str; 2] {
        if self.is_forces() {
            FORCE_KEYS
        } else {
            MOTION_KEYS
        }
    }
}

/// The scene keys of joint-force drives, joint 1 first.
pub const FORCE_KEYS: [&str; 2] = ["drive.f1", "drive.f2"];
/// The scene keys of prescribed joint motions, joint 1 first.
pub const MOTION_KEYS: [&str; 2] = ["drive.q1", "drive.q2"];

impl fmt::Display for Drive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Drive::Forces { f1, f2 } => write!(f, "forces: f1(t) = {f1}, f2(t) = {f2}"),
            Drive::Motion { q1, q2 } => write!(f, "motion: q1(t) = {q1}, q2(t) = {q2}"),
        }
    }
}

/// Value, first and second derivative of a pair-valued function of time by `Dual2`.
fn second_derivatives(
    t: f64,
    g: impl Fn(Dual2<f64>) -> [Dual2<f64>; 2],
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let [a, b] = g(Dual2::from_re(t).derivative());
    ([a.re, b.re], [a.v1, b.v1], [a.v2, b.v2])
}
