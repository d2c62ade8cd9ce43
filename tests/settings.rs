//! The solvers' settings (`integrate::settings::Integration`, `inverse::{bisection, horizon,
//! stable}::Params`): their defaults are the scene reader's defaults, and `validate()` refuses
//! what the reader refuses, naming the same dotted key.

use flexlink::integrate::settings::Integration;
use flexlink::inverse::{bisection, horizon, stable};
use flexlink::scene::{Scene, SceneError};

const SCENE: &str = include_str!("../golden/scenes/cpr.toml");

/// The scene with `line` (`key = value`) in its `[solver]` section, in place of the scene's own
/// line for that key if it has one.
fn with_solver_key(line: &str) -> Result<Scene, SceneError> {
    let key = line.split('=').next().unwrap_or("").trim();
    let kept: Vec<&str> = SCENE
        .lines()
        .filter(|l| key.is_empty() || l.split('=').next().map(str::trim) != Some(key))
        .collect();
    let text = kept
        .join("\n")
        .replacen("[solver]\n", &format!("[solver]\n{line}\n"), 1);
    assert!(text.contains(line), "cpr.toml has no [solver] line");
    Scene::from_str(&text, "cpr.toml")
}

#[test]
fn defaults_are_the_readers_and_validate() {
    let s = with_solver_key("").unwrap();
    let sv = s.solver.unwrap();
    assert_eq!(sv.integration, Integration::default());
    assert_eq!(sv.horizon, horizon::Params::default());
    assert_eq!(sv.stable, stable::Params::default());
    // cpr.toml sets epsilon, kappa and max_iterations (the paper's values); step4 is default.
    assert_eq!(sv.bisection.step4, bisection::Params::default().step4);
    assert_eq!(Integration::default().validate(), Ok(()));
    assert_eq!(bisection::Params::default().validate(), Ok(()));
    assert_eq!(horizon::Params::default().validate(), Ok(()));
    assert_eq!(stable::Params::default().validate(), Ok(()));
}

/// Each case: the scene line, and the settings value `validate()` sees for it.
#[test]
fn validate_names_the_key_the_reader_names() {
    type Case = (
        &'static str,
        &'static str,
        Box<dyn Fn() -> Option<&'static str>>,
    );
    let key_of = |r: Result<(), flexlink::validate::Invalid>| r.err().map(|e| e.key);
    let cases: Vec<Case> = vec![
        (
            "kappa = -1",
            "solver.kappa",
            Box::new(move || {
                key_of(
                    bisection::Params {
                        kappa: -1.0,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "epsilon = 0",
            "solver.epsilon",
            Box::new(move || {
                key_of(
                    bisection::Params {
                        epsilon: 0.0,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "rho_inf = 1.5",
            "solver.rho_inf",
            Box::new(move || {
                key_of(
                    Integration {
                        rho_inf: 1.5,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "substeps = 0",
            "solver.substeps",
            Box::new(move || {
                key_of(
                    Integration {
                        substeps: Some(0),
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "rtol = 2",
            "solver.rtol",
            Box::new(move || {
                key_of(
                    Integration {
                        rtol: Some(2.0),
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "horizon_lambda = -1",
            "solver.horizon_lambda",
            Box::new(move || {
                key_of(
                    horizon::Params {
                        lambda: -1.0,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "horizon_continuation = 0",
            "solver.horizon_continuation",
            Box::new(move || {
                key_of(
                    horizon::Params {
                        continuation: 0,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "stable_max_iterations = 0",
            "solver.stable_max_iterations",
            Box::new(move || {
                key_of(
                    stable::Params {
                        max_iterations: 0,
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
        (
            "post_actuation = -0.1",
            "solver.post_actuation",
            Box::new(move || {
                key_of(
                    stable::Params {
                        post_actuation: Some(-0.1),
                        ..Default::default()
                    }
                    .validate(),
                )
            }),
        ),
    ];
    for (line, key, validate) in cases {
        let e = with_solver_key(line).expect_err(line);
        assert_eq!(e.key(), Some(key), "reader on {line}: {e}");
        assert_eq!(validate(), Some(key), "validate() on {line}");
    }
}

#[test]
fn a_nan_never_validates() {
    let nan = f64::NAN;
    assert!(
        bisection::Params {
            kappa: nan,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    assert!(
        horizon::Params {
            lambda: nan,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    assert!(
        stable::Params {
            lambda: nan,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    assert!(
        Integration {
            rho_inf: nan,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
}
