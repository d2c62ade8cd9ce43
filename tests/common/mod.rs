//! Shared helpers of the integration tests: model strategies and tolerances.
#![allow(dead_code)]

use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::scene::{Configuration, JointKind};
use proptest::prelude::*;

/// Relative tolerance for two computations of the same exact quantity in f64 that differ only
/// in the order of their operations (sums of O(100) terms): 1e4 ulps.
pub const ROUNDING: f64 = 1e4 * f64::EPSILON;

pub const CONFIGS: [Configuration; 4] = [
    Configuration::RR,
    Configuration::RP,
    Configuration::PR,
    Configuration::PP,
];

/// A random robot and a random admissible state (q, q̇).
#[derive(Clone, Debug)]
pub struct Case {
    pub model: Model,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

pub fn model_strategy() -> impl Strategy<Value = Model> {
    (
        0usize..4,
        0.1f64..2.0,
        0.2f64..3.0,
        -3.0f64..3.0,
        -3.0f64..3.0,
        0usize..7,
        (0.01f64..2.0, 0.01f64..2.0, 1.0f64..1e4),
        prop::option::of(0.0f64..1.0),
        prop::option::of((0.0f64..0.1, 0.0f64..0.01, any::<bool>())),
    )
        .prop_map(|(c, l1, l2, a0, b0, n, (m1, m2, ei), mt, damp)| {
            let configuration = CONFIGS[c];
            let geometry = Geometry {
                configuration,
                l1,
                l2,
                alpha0: if configuration.joint1() == JointKind::Prismatic {
                    a0
                } else {
                    0.0
                },
                beta0: if configuration.joint2() == JointKind::Prismatic {
                    b0
                } else {
                    0.0
                },
            };
            Model::new(
                geometry,
                n,
                m1,
                m2,
                ei,
                mt,
                damp.map(|(alpha, beta, joints)| Rayleigh {
                    alpha,
                    beta,
                    joints,
                }),
                None,
            )
        })
}

pub fn case_strategy() -> impl Strategy<Value = Case> {
    model_strategy().prop_flat_map(|model| {
        let dofs = model.dofs();
        let l2 = model.geometry.l2;
        let q2 = if model.configuration().joint2() == JointKind::Prismatic {
            (0.0..=l2).boxed()
        } else {
            (-3.2f64..3.2).boxed()
        };
        (
            Just(model),
            -2.0f64..2.0,
            q2,
            prop::collection::vec(-0.1f64..0.1, dofs - 2),
            prop::collection::vec(-2.0f64..2.0, dofs),
        )
            .prop_map(|(model, q1, q2, u, qd)| {
                let mut q = vec![q1, q2];
                q.extend(u.iter().map(|x| x * model.geometry.l2));
                Case { model, q, qd }
            })
    })
}

/// max |a − b| over entries, relative to max(|b|, floor).
pub fn rel_err(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let scale = b.iter().fold(floor, |s, x| s.max(x.abs()));
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    if d.is_nan() {
        f64::INFINITY
    } else if d == 0.0 {
        0.0
    } else {
        d / scale
    }
}

/// Proptest settings: `PROPTEST_CASES` cases (default 64), no regression files.
pub fn proptest_config() -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        ..proptest::test_runner::Config::default()
    }
}
