//! The rigid robot (SPEC §1 "Rigid model", "Rigid inverse kinematics"): closed-form IK, rates
//! from the tip Jacobian, inverse dynamics, and the errors for points it cannot reach.
//! Expected values: forward kinematics, central finite differences of joint motions, the
//! hand-derived rigid models of `common::rigid_by_hand`, and the gravity potential.

#![allow(clippy::needless_range_loop)] // index loops read as the formulas do

mod common;

use common::*;
use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::rigid::{
    IkError, JointState, inverse_kinematics, joint_state, rigid_force, rigid_trajectory,
};
use flexlink::robot::{Branch, Configuration, JointKind};
use flexlink::scene::Scene;
use flexlink::trajectory::Trajectory;
use proptest::prelude::*;

/// A rigid robot and a regular joint state: away from the singular poses by a margin, d2 inside
/// [0, L2].
fn regular_case() -> impl Strategy<Value = (Model, JointState, Branch)> {
    model_strategy()
        .prop_filter("a regular pose exists", |m| {
            let g = &m.geometry;
            match g.configuration {
                // RP: some d2 in [0, L2] on SPEC's root; PP: not both joints along Y.
                Configuration::RP => -g.l1 * g.beta0.cos() + 0.1 * g.l1 < 0.9 * g.l2,
                Configuration::PP => (g.alpha0 + g.beta0).cos().abs() > 0.1,
                _ => true,
            }
        })
        .prop_flat_map(|m| {
            let rigid = m.rigid();
            let g = rigid.geometry.clone();
            (
                Just(rigid),
                -3.0f64..3.0,
                0.0f64..1.0,
                prop::array::uniform2(-2.0f64..2.0),
                prop::array::uniform2(-5.0f64..5.0),
            )
                .prop_filter_map("regular pose", move |(rigid, q1, s2, qd, qdd)| {
                    let q2 = match g.configuration {
                        Configuration::RR | Configuration::PR => -3.0 + 6.0 * s2,
                        // RP: map into [max(0, −L1 cos β0 + margin), L2], where SPEC's root lives.
                        Configuration::RP => {
                            let lo = (-g.l1 * g.beta0.cos() + 0.1 * g.l1).max(0.0);
                            lo + s2 * (g.l2 - lo)
                        }
                        Configuration::PP => s2 * g.l2,
                    };
                    let ok = match g.configuration {
                        Configuration::RR => q2.sin().abs() > 0.05,
                        Configuration::PR => (g.alpha0 + q2).sin().abs() > 0.05,
                        // SPEC takes the root d2 = −L1 cos β0 + √(…), i.e. d2 + L1 cos β0 ≥ 0.
                        Configuration::RP => q2 + g.l1 * g.beta0.cos() > 0.05 * g.l1,
                        Configuration::PP => (g.alpha0 + g.beta0).cos().abs() > 0.05,
                    };
                    let branch = match g.configuration {
                        Configuration::RR if q2.sin() < 0.0 => Branch::Negative,
                        Configuration::PR if (g.alpha0 + q2).sin() < 0.0 => Branch::Negative,
                        _ => Branch::Positive,
                    };
                    ok.then_some((
                        rigid,
                        JointState {
                            q: [q1, q2],
                            qd,
                            qdd,
                        },
                        branch,
                    ))
                })
        })
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - (a / t).round() * t
}

/// Tip position, velocity and acceleration of a joint motion q + q̇t + ½q̈t², by central finite
/// differences of forward kinematics (step h = 1e-4 s: error O(h²) ≈ 1e-8 of the scale).
fn tip_motion(g: &Geometry, s: &JointState) -> [[f64; 2]; 3] {
    let h = 1e-4;
    let at = |t: f64| {
        g.rigid_tip(
            s.q[0] + s.qd[0] * t + 0.5 * s.qdd[0] * t * t,
            s.q[1] + s.qd[1] * t + 0.5 * s.qdd[1] * t * t,
        )
    };
    let (p, pp, pm) = (at(0.0), at(h), at(-h));
    let v = [(pp[0] - pm[0]) / (2.0 * h), (pp[1] - pm[1]) / (2.0 * h)];
    let a = [
        (pp[0] - 2.0 * p[0] + pm[0]) / (h * h),
        (pp[1] - 2.0 * p[1] + pm[1]) / (h * h),
    ];
    [p, v, a]
}

proptest! {
    #![proptest_config(proptest_config())]

    /// IK inverts forward kinematics on the branch of the pose.
    #[test]
    fn ik_inverts_forward_kinematics((m, s, branch) in regular_case()) {
        let g = &m.geometry;
        let p = g.rigid_tip(s.q[0], s.q[1]);
        let q = inverse_kinematics(g, branch, 0.0, p).unwrap();
        let scale = g.l1 + g.l2;
        for k in 0..2 {
            let d = if m.is_revolute(k) { wrap(q[k] - s.q[k]) * scale } else { q[k] - s.q[k] };
            prop_assert!(d.abs() <= 1e-9 * scale, "q{k}: {} vs {}", q[k], s.q[k]);
        }
    }

    /// q̇ = J⁻¹χ̇ and q̈ = J⁻¹(χ̈ − J̇q̇) recover the joint motion that produced χ̇, χ̈.
    #[test]
    fn rates_invert_the_tip_jacobian((m, s, branch) in regular_case()) {
        let got = joint_state(&m.geometry, branch, 0.0, tip_motion(&m.geometry, &s)).unwrap();
        // FD error ~1e-8 amplified by J⁻¹ (≤ 20× by the regular-pose margin).
        for k in 0..2 {
            prop_assert!((got.qd[k] - s.qd[k]).abs() <= 1e-5 * (1.0 + s.qd[k].abs()));
            prop_assert!((got.qdd[k] - s.qdd[k]).abs() <= 1e-3 * (1.0 + s.qdd[k].abs()));
        }
    }

    /// f = M_r q̈ + C_r q̇ + α M_r q̇ with the hand-derived rigid model.
    #[test]
    fn inverse_dynamics_matches_hand_model((m, s, _b) in regular_case()) {
        let f = rigid_force(&m, &s);
        let (mh, ch) = rigid_by_hand(&m, s.q, s.qd);
        let alpha = m.damping.filter(|d| d.joints).map_or(0.0, |d| d.alpha);
        let scale = mh.abs().max() * (1.0 + s.qdd[0].abs() + s.qdd[1].abs() + s.qd[0].powi(2) + s.qd[1].powi(2));
        for k in 0..2 {
            let want = mh[(k, 0)] * (s.qdd[0] + alpha * s.qd[0])
                + mh[(k, 1)] * (s.qdd[1] + alpha * s.qd[1])
                + ch[k];
            prop_assert!((f[k] - want).abs() <= ROUNDING * scale, "f{k}: {} vs {want}", f[k]);
        }
    }

    /// Gravity: the generalized force is −∂P_g/∂q, P_g evaluated directly, by central differences.
    #[test]
    fn gravity_force_is_minus_potential_gradient(c in case_strategy(), g in prop::array::uniform2(-10.0f64..10.0)) {
        let mut m = c.model.clone();
        m.gravity = Some(g);
        let e = m.evaluate(&c.q, &c.qd);
        let h = 1e-6;
        let scale = (m.m1 + m.m2 * m.geometry.l2 + m.payload.unwrap_or(0.0)) * 10.0 * (m.geometry.l1 + m.geometry.l2);
        for k in 0..m.dofs() {
            let (mut qp, mut qm) = (c.q.clone(), c.q.clone());
            qp[k] += h;
            qm[k] -= h;
            let fd = -(m.gravity_potential(&qp) - m.gravity_potential(&qm)) / (2.0 * h);
            prop_assert!((e.gravity[k] - fd).abs() <= 1e-7 * scale, "k={k}: {} vs {fd}", e.gravity[k]);
        }
    }
}

fn robot(configuration: Configuration, alpha0: f64, beta0: f64) -> Model {
    let geometry = Geometry {
        configuration,
        l1: 0.5,
        l2: 0.6,
        alpha0,
        beta0,
    };
    let damping = Some(Rayleigh {
        alpha: 0.01,
        beta: 0.0,
        joints: true,
    });
    Model::new(geometry, 0, 0.4, 0.3, 1.0, Some(0.05), damping, None)
}

fn circle(center: [f64; 2], radius: f64) -> Trajectory {
    Trajectory::Circle {
        center,
        radius,
        omega: 1.0,
        phase: 0.0,
    }
}

fn expect_err(m: &Model, traj: &Trajectory, what: &str) -> String {
    let e = rigid_trajectory(m, traj, Branch::Positive, 6.3, 630).unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("t = ") && s.contains("point ("),
        "names time and point: {s}"
    );
    assert!(s.contains(what), "{s}");
    assert_eq!(s.lines().count(), 1);
    s
}

#[test]
fn unreachable_points_are_errors_naming_time_and_point() {
    // RR: the circle leaves the annulus |L1 − L2| ≤ |χ| ≤ L1 + L2 = 1.1 m.
    expect_err(
        &robot(Configuration::RR, 0.0, 0.0),
        &circle([0.9, 0.0], 0.3),
        "outside the workspace",
    );
    // RP: |χ| < L1 needs d2 < 0; |χ| > L1 + L2 needs d2 > L2.
    let e = expect_err(
        &robot(Configuration::RP, 0.0, 0.0),
        &circle([0.0, 0.0], 0.3),
        "d2 = ",
    );
    assert!(e.contains("-0.2"), "{e}");
    expect_err(
        &robot(Configuration::RP, 0.0, 0.0),
        &circle([0.0, 0.0], 1.2),
        "outside [0, L2",
    );
    // PR: |x − L1 cos α0| > L2.
    expect_err(
        &robot(Configuration::PR, 0.2, 0.0),
        &circle([0.5, 0.0], 0.7),
        "exceeds L2",
    );
    // PP with cos(α0 + β0) = 0: both joints slide along Y.
    expect_err(
        &robot(Configuration::PP, 0.3, std::f64::consts::FRAC_PI_2 - 0.3),
        &circle([0.5, 0.0], 0.1),
        "cos(α0 + β0) = 0",
    );
    // PP: d2 outside [0, L2].
    expect_err(
        &robot(Configuration::PP, 0.0, 0.0),
        &circle([0.5, 0.0], 0.3),
        "d2 = ",
    );
}

#[test]
fn singular_poses_are_errors() {
    let m = robot(Configuration::RR, 0.0, 0.0);
    // Stretched at t = 0: |χ| = L1 + L2.
    let stretched = Trajectory::from_exprs("1.1 - 0.1*t", "0.1*t").unwrap();
    let e = rigid_trajectory(&m, &stretched, Branch::Positive, 1.0, 10).unwrap_err();
    assert!(matches!(e, IkError::Singular { t, .. } if t == 0.0), "{e}");
    // Folded at t = 0: |χ| = |L1 − L2| = 0.1 m.
    let folded = Trajectory::from_exprs("0.1 + 0.1*t", "0.05*t").unwrap();
    let e = rigid_trajectory(&m, &folded, Branch::Positive, 1.0, 10).unwrap_err();
    assert!(matches!(e, IkError::Singular { .. }), "{e}");
    assert!(e.to_string().contains("singular pose"));
}

/// Along the grid, R-joint angles are continuous (unwrapped), and both RR branches reach the
/// same tip.
#[test]
fn grid_is_continuous_and_branches_agree() {
    let m = robot(Configuration::RR, 0.0, 0.0);
    let traj = circle([0.0, 0.0], 0.8); // circles the base: θ1 grows by 2π
    for branch in [Branch::Positive, Branch::Negative] {
        let rows = rigid_trajectory(&m, &traj, branch, 6.3, 630).unwrap();
        for w in rows.windows(2) {
            assert!((w[1].state.q[0] - w[0].state.q[0]).abs() < 0.1);
        }
        assert!((rows.last().unwrap().state.q[0] - rows[0].state.q[0] - 6.3).abs() < 1e-9);
        for r in &rows {
            let p = m.geometry.rigid_tip(r.state.q[0], r.state.q[1]);
            let (want, _, _) = traj.derivatives(r.t);
            assert!((p[0] - want[0]).hypot(p[1] - want[1]) < 1e-12);
            assert_eq!(r.state.q[1] > 0.0, branch == Branch::Positive);
        }
    }
}

/// The golden-scene grid of `flexlink rigid` is t_i = i·T/m, i = 0…m.
#[test]
fn paper_scenes_run_on_their_grid() {
    for name in ["cpr.toml", "crp.toml", "rr.toml", "pp.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("golden/scenes")
            .join(name);
        let scene = Scene::from_file(&path).unwrap();
        let model = Model::from_robot(&scene.robot).unwrap();
        let s = scene.solver.as_ref().unwrap();
        let rows = rigid_trajectory(
            &model.rigid(),
            scene.trajectory.as_ref().unwrap(),
            scene.robot.joints.branch,
            s.duration,
            s.steps,
        )
        .unwrap();
        assert_eq!(rows.len(), s.steps + 1);
        assert_eq!(rows.last().unwrap().t, s.duration);
        assert!(
            rows.iter()
                .all(|r| r.f.iter().chain(&r.state.q).all(|x| x.is_finite()))
        );
        if model.configuration().joint2() == JointKind::Prismatic {
            assert!(
                rows.iter()
                    .all(|r| (0.0..=model.geometry.l2).contains(&r.state.q[1]))
            );
        }
    }
}

/// An RR arm with L1 = L2 = 0.5 m on a circle of radius 0.25 m about (0.25, 0): the circle
/// passes through the base, where ∂χ/∂θ1 = (−y, x) vanishes.
fn through_the_base(phase: f64) -> (Model, Trajectory) {
    let geometry = Geometry {
        configuration: Configuration::RR,
        l1: 0.5,
        l2: 0.5,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let m = Model::new(geometry, 0, 0.4, 0.3, 1.0, None, None, None);
    let traj = Trajectory::Circle {
        center: [0.25, 0.0],
        radius: 0.25,
        omega: 1.0,
        phase,
    };
    (m, traj)
}

/// Phase π: the tip is at the base at t = 0, a singular pose (the reach-scaled smallest
/// singular value of J is of the order of rounding there).
#[test]
fn a_path_through_the_base_at_a_grid_time_is_singular() {
    let (m, traj) = through_the_base(std::f64::consts::PI);
    let e = rigid_trajectory(&m, &traj, Branch::Positive, 1.0, 10).unwrap_err();
    assert!(matches!(e, IkError::Singular { t, .. } if t == 0.0), "{e}");
    let s = e.to_string();
    assert!(s.starts_with("t = 0 s: point (0, "), "{s}");
    assert!(s.contains("smallest singular value"), "{s}");
    assert_eq!(s.lines().count(), 1);
}

/// Phase 3: the tip passes through the base at t = π − 3 ≈ 0.1416 s, between the grid times
/// 0.1 and 0.2. The polar angle of a point on a circle through the origin moves at ω/2 and
/// jumps by π at the origin (inscribed angle), so θ1 jumps by π while q̇1 ≈ 0.5 rad/s at both
/// ends predicts about 0.05 rad: a branch change naming both times and points.
#[test]
fn a_path_through_the_base_between_grid_times_is_a_branch_change() {
    let (m, traj) = through_the_base(3.0);
    for (steps, t0, t1) in [(10, 0.1, 0.2), (1000, 0.141, 0.142)] {
        let e = rigid_trajectory(&m, &traj, Branch::Positive, 1.0, steps).unwrap_err();
        match &e {
            IkError::BranchChange {
                t0: a,
                t1: b,
                joint,
                dq,
                ..
            } => {
                assert!((a - t0).abs() < 1e-12 && (b - t1).abs() < 1e-12, "{e}");
                assert_eq!(*joint, 1);
                assert!((dq.abs() - std::f64::consts::PI).abs() < 0.2, "{e}");
            }
            other => panic!("expected a branch change, got {other}"),
        }
        let s = e.to_string();
        assert!(s.contains("point (") && s.contains("t = "), "{s}");
        assert_eq!(s.lines().count(), 1);
    }
    // the same circle shifted off the base is accepted on both grids
    let mut off = traj.clone();
    if let Trajectory::Circle { center, .. } = &mut off {
        *center = [0.35, 0.0];
    }
    for steps in [10, 1000] {
        assert!(rigid_trajectory(&m, &off, Branch::Positive, 1.0, steps).is_ok());
    }
}

/// A path expression with an infinite rate at a grid time names the key, the expression and
/// the time through the rigid sampler.
#[test]
fn a_path_with_an_infinite_rate_is_an_error_of_the_sampler() {
    let m = robot(Configuration::RR, 0.0, 0.0);
    let traj = Trajectory::from_exprs("0.5 + 0.1*sqrt(t)", "0.3").unwrap();
    let e = rigid_trajectory(&m, &traj, Branch::Positive, 0.5, 5).unwrap_err();
    assert_eq!(
        e.to_string(),
        "trajectory.x = \"0.5 + 0.1*sqrt(t)\" is not finite at t = 0 s: value 0.5, first \
         derivative NaN, second derivative NaN"
    );
    // 0.5 + 0.1·t^2.5 has finite derivatives at 0 (0.5, 0, 0): the tip starts at rest
    let traj = Trajectory::from_exprs("0.5 + 0.1*t^2.5", "0.3").unwrap();
    let rows = rigid_trajectory(&m, &traj, Branch::Positive, 0.5, 5).unwrap();
    assert_eq!(rows[0].state.qd, [0.0, 0.0]);
    assert_eq!(rows[0].state.qdd.map(f64::abs), [0.0, 0.0]);
}
