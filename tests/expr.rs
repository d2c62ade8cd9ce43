//! The expression language of scene files (`src/expr.rs`): values against hand computation,
//! derivatives against analytic derivatives and central finite differences, and parse errors
//! by their exact message.

use flexlink::expr::{Expr, ExprError, MAX_NESTING};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Values of short expressions are within a few roundings of the hand-computed value: each
/// operation rounds once (½ ulp) and libm's sin/exp/... are within 1 ulp, so 8·ε relative.
const VALUE_TOL: f64 = 8.0 * f64::EPSILON;

/// AD derivatives against analytic ones evaluated in f64: both sides accumulate a few tens of
/// roundings through the chain rule, so 64·ε relative to the size of the numbers involved.
const DERIV_TOL: f64 = 64.0 * f64::EPSILON;

/// Step of the central finite differences.
const FD_STEP: f64 = 1e-6;
/// Tolerance of AD against central differences, as in Pinocchio's checks: √step, relative to
/// 1 + |derivative|. The difference's own error is h²/6·|f'''| (≈ 2e-13·|f'''|) plus rounding
/// ε·|f|/h (≈ 2e-10·|f|), both far below this for the bounded expressions generated below; a
/// wrong derivative is off by O(1).
const FD_TOL: f64 = 1e-3;

fn close(a: f64, b: f64, rel: f64) -> bool {
    // NaN fails
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

fn parse(src: &str) -> Expr {
    match Expr::parse(src) {
        Ok(e) => e,
        Err(e) => panic!("`{src}` should parse: {e}"),
    }
}

fn err(src: &str) -> String {
    match Expr::parse(src) {
        Ok(_) => panic!("`{src}` should not parse"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn values_match_hand_computation() {
    let cases: &[(&str, f64, f64)] = &[
        ("1+2*3", 0.0, 7.0),
        ("(1+2)*3", 0.0, 9.0),
        ("10-4-3", 0.0, 3.0),
        ("10/4/5", 0.0, 0.5),
        ("2^3^2", 0.0, 512.0),
        ("-t^2", 3.0, -9.0),
        ("(-t)^2", 3.0, 9.0),
        ("-2^2", 0.0, -4.0),
        ("2^-1", 0.0, 0.5),
        ("2*-t", 1.5, -3.0),
        ("--t", 2.0, 2.0),
        ("+t", 2.0, 2.0),
        ("1e-3*t", 2.0, 0.002),
        ("2.5E+2", 0.0, 250.0),
        (".5 + 2.", 0.0, 2.5),
        ("t^0.5", 4.0, 2.0),
        ("2^t", 3.0, 8.0),
        ("t^-2", 2.0, 0.25),
        (" 3 * ( t + 1 ) ", 1.0, 6.0),
        ("sin(pi/2)", 0.0, 1.0),
        ("cos(pi)", 0.0, -1.0),
        ("cos(0)+exp(0)+ln(1)+sqrt(4)+abs(-3)+tan(0)", 0.0, 7.0),
        ("exp(1)", 0.0, std::f64::consts::E),
        ("ln(exp(t))", 0.7, 0.7),
        ("min(t, 2) + max(t, 2)", 5.0, 7.0),
        ("min(t, 2) - max(t, 2)", -1.0, -3.0),
        ("abs(t)", -2.5, 2.5),
        ("0.4 + 0.2*sin(pi*t/3 - pi/2)", 1.5, 0.4),
        ("sin(2*t)^2", 0.3, 0.6_f64.sin().powi(2)),
        ("\tt\n*\n2", 1.0, 2.0),
    ];
    for &(src, t, want) in cases {
        let e = parse(src);
        let got = e.eval_f64(t);
        assert!(
            close(got, want, VALUE_TOL),
            "{src} at t = {t}: got {got}, want {want}"
        );
        let dual = e.derivatives(t).0;
        assert!(
            close(dual, got, VALUE_TOL),
            "{src}: derivatives().0 = {dual}, value {got}"
        );
    }
}

#[test]
fn a_long_flat_sum_parses_and_evaluates() {
    // chains of + and * are n-ary, so a long sum is not deep
    let src = vec!["t"; 100_000].join("+");
    let e = parse(&src);
    assert_eq!(e.eval_f64(1.0), 100_000.0);
}

#[test]
fn constants_fold() {
    assert!(parse("2*pi + sqrt(4)").is_constant());
    assert!(!parse("2*t").is_constant());
    assert_eq!(parse("3").source(), "3");
    assert_eq!(parse(" sin( t ) ").to_string(), " sin( t ) ");
}

/// (expression, analytic f, f', f'')
type Analytic = (&'static str, fn(f64) -> [f64; 3]);

#[test]
fn derivatives_match_analytic() {
    let cases: &[Analytic] = &[
        ("sin(2*t)^2", |t| {
            [
                (2.0 * t).sin().powi(2),
                2.0 * (4.0 * t).sin(),
                8.0 * (4.0 * t).cos(),
            ]
        }),
        ("exp(-t^2)", |t| {
            let g = (-t * t).exp();
            [g, -2.0 * t * g, (4.0 * t * t - 2.0) * g]
        }),
        ("t^3", |t| [t.powi(3), 3.0 * t * t, 6.0 * t]),
        ("2^t", |t| {
            let l = 2f64.ln();
            [2f64.powf(t), l * 2f64.powf(t), l * l * 2f64.powf(t)]
        }),
        ("sqrt(1+t^2)", |t| {
            let r = (1.0 + t * t).sqrt();
            [r, t / r, 1.0 / (r * r * r)]
        }),
        ("ln(t)", |t| [t.ln(), 1.0 / t, -1.0 / (t * t)]),
        ("tan(t)", |t| {
            let s2 = 1.0 / t.cos().powi(2);
            [t.tan(), s2, 2.0 * s2 * t.tan()]
        }),
        ("t^1.5", |t| [t.powf(1.5), 1.5 * t.sqrt(), 0.75 / t.sqrt()]),
        ("1/t", |t| [1.0 / t, -1.0 / (t * t), 2.0 / (t * t * t)]),
        ("abs(t - 3)", |t| [(t - 3.0).abs(), -1.0, 0.0]),
        ("max(t^2, 0.5)", |t| [(t * t).max(0.5), 2.0 * t, 2.0]),
        ("min(t^2, 0.5)", |t| [(t * t).min(0.5), 0.0, 0.0]),
        ("0.2*cos(-1.0471975511965976*t + pi)", |t| {
            let w = -1.047_197_551_196_597_6_f64;
            let a = w * t + std::f64::consts::PI;
            [0.2 * a.cos(), -0.2 * w * a.sin(), -0.2 * w * w * a.cos()]
        }),
    ];
    for (src, analytic) in cases {
        let e = parse(src);
        for t in [0.9, 1.3, 2.2] {
            let (f, d1, d2) = e.derivatives(t);
            let [af, ad1, ad2] = analytic(t);
            for (what, got, want) in [("f", f, af), ("f'", d1, ad1), ("f''", d2, ad2)] {
                assert!(
                    close(got, want, DERIV_TOL),
                    "{src} at t = {t}: {what} = {got}, analytic {want}"
                );
            }
        }
    }
}

#[test]
fn derivatives_agree_with_num_dual_directly() {
    let e = parse("exp(sin(t)) * t^2");
    let t = 0.37;
    let (f, d1, d2) = num_dual::second_derivative(|x| e.eval(x), t);
    assert_eq!(e.derivatives(t), (f, d1, d2));
    let (g, g1) = num_dual::first_derivative(|x| e.eval(x), t);
    assert_eq!((g, g1), (f, d1));
}

#[test]
fn error_messages() {
    let cases: &[(&str, &str)] = &[
        ("", "empty expression"),
        ("   ", "empty expression"),
        (
            "sin(t",
            "unbalanced parentheses: `(` at column 4 is never closed",
        ),
        (
            "(t + (1)",
            "unbalanced parentheses: `(` at column 1 is never closed",
        ),
        (
            "t)",
            "unbalanced parentheses: `)` at column 2 has no matching `(`",
        ),
        (
            ")",
            "unbalanced parentheses: `)` at column 1 has no matching `(`",
        ),
        (
            "foo(t)",
            "unknown function `foo` at column 1 (known: sin, cos, tan, exp, ln, sqrt, abs, min, max)",
        ),
        (
            "x + 1",
            "unknown identifier `x` at column 1 (the variable is `t`, the constant `pi`)",
        ),
        (
            "2 t",
            "unexpected `t` at column 3, expected an operator or the end of the expression",
        ),
        ("2 $ 3", "unexpected character '$' at column 3"),
        ("2 \u{7} 3", "unexpected character '\\u{7}' at column 3"),
        ("t\n+ é", "unexpected character 'é' at column 5"),
        (
            "min(t)",
            "function `min` at column 1 takes 2 argument(s), got 1",
        ),
        (
            "sin(t, 1)",
            "function `sin` at column 1 takes 1 argument(s), got 2",
        ),
        ("1e", "malformed number `1e` at column 1"),
        ("1e999", "malformed number `1e999` at column 1"),
        (".", "malformed number `.` at column 1"),
        (
            "1 +",
            "unexpected end of expression at column 4, expected a number, `t`, `pi`, a function or `(`",
        ),
        (
            "sin",
            "unexpected end of expression at column 4, expected `(` after a function name",
        ),
        (
            "()",
            "unexpected `)` at column 2, expected a number, `t`, `pi`, a function or `(`",
        ),
        (
            "sin(t,)",
            "unexpected `)` at column 7, expected a number, `t`, `pi`, a function or `(`",
        ),
        ("(1 2)", "unexpected number `2` at column 4, expected `)`"),
        (
            "1.2.3",
            "unexpected number `0.3` at column 4, expected an operator or the end of the expression",
        ),
    ];
    for (src, want) in cases {
        assert_eq!(err(src), *want, "for {src:?}");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let deep = [
        "(".repeat(100_000),
        format!("{}t{}", "(".repeat(100_000), ")".repeat(100_000)),
        format!("{}t", "-".repeat(100_000)),
        format!("{}2", "2^".repeat(100_000)),
        format!("{}t{}", "sin(".repeat(100_000), ")".repeat(100_000)),
    ];
    for src in &deep {
        match Expr::parse(src) {
            Err(ExprError::TooDeep { limit, .. }) => assert_eq!(limit, MAX_NESTING),
            other => panic!("expected TooDeep, got {other:?}"),
        }
    }
    // a modest nesting is fine
    let ok = format!("{}t{}", "(".repeat(50), ")".repeat(50));
    assert_eq!(parse(&ok).eval_f64(2.0), 2.0);
}

/// Smooth expressions in t built from the whole language except the kinks (abs, min, max),
/// kept bounded so that central differences are accurate.
fn smooth_expr() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("t".to_string()),
        (-2.0..2.0f64).prop_map(|c| format!("({c:.3})")),
        (-2.0..2.0f64).prop_map(|c| format!("({c:.3}*t)")),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} - {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} * {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("{a} / (2 + sin({b}))")),
            inner.clone().prop_map(|a| format!("sin({a})")),
            inner.clone().prop_map(|a| format!("cos({a})")),
            inner.clone().prop_map(|a| format!("exp(sin({a}))")),
            inner.clone().prop_map(|a| format!("sqrt(2 + cos({a}))")),
            inner.clone().prop_map(|a| format!("ln(2 + sin({a}))")),
            inner.clone().prop_map(|a| format!("tan(0.5*sin({a}))")),
            inner.clone().prop_map(|a| format!("cos({a})^3")),
            inner.clone().prop_map(|a| format!("(1.5 + sin({a}))^2.5")),
            (inner.clone(), inner).prop_map(|(a, b)| format!("(1.5 + sin({a}))^cos({b})")),
        ]
    })
}

/// A fixed seed, so runs repeat; `PROPTEST_RNG_SEED` overrides it and `PROPTEST_CASES` sets
/// the number of cases.
fn config() -> ProptestConfig {
    let config = ProptestConfig::default();
    let rng_seed = match config.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x5eed_e4e5),
        seed => seed,
    };
    ProptestConfig { rng_seed, ..config }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_strings_never_panic(src in any::<String>()) {
        check_no_panic(&src)?;
    }

    #[test]
    fn expression_like_strings_never_panic(src in "[-+*/^(),. 0-9eEtpisncoaxqrlbmd]{0,40}") {
        check_no_panic(&src)?;
    }

    #[test]
    fn derivatives_match_central_differences(src in smooth_expr(), t in -2.0..2.0f64) {
        let e = parse(&src);
        let (f, d1, d2) = e.derivatives(t);
        let h = FD_STEP;
        let fd1 = (e.eval_f64(t + h) - e.eval_f64(t - h)) / (2.0 * h);
        let fd2 = (e.derivatives(t + h).1 - e.derivatives(t - h).1) / (2.0 * h);
        prop_assert!(f.is_finite(), "{src}: f({t}) = {f}");
        let value = e.eval_f64(t);
        prop_assert!(close(f, value, DERIV_TOL), "{src}: Dual2 value {f}, f64 value {value}");
        prop_assert!(close(d1, fd1, FD_TOL), "{src} at {t}: f' = {d1}, central difference {fd1}");
        prop_assert!(close(d2, fd2, FD_TOL), "{src} at {t}: f'' = {d2}, central difference {fd2}");
    }
}

fn check_no_panic(src: &str) -> Result<(), TestCaseError> {
    match Expr::parse(src) {
        Ok(e) => {
            // any value is fine, including NaN; it must just not panic
            let _ = e.eval_f64(0.5);
            let _ = e.derivatives(-0.5);
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.is_empty());
            prop_assert!(
                !msg.contains('\n') && !msg.contains('\r'),
                "two lines: {msg:?}"
            );
        }
    }
    Ok(())
}

/// x^p with a constant non-integer p at x = 0: the analytic limits where they are finite.
/// Expected values: d/dt t^p = p·t^(p−1), d²/dt² t^p = p(p−1)·t^(p−2), evaluated by hand at
/// t = 0 (0 for every order below p; 2 for the second derivative of t²).
#[test]
fn powers_at_zero_take_their_analytic_limits() {
    let at0: &[(&str, [f64; 3])] = &[
        ("t^2.5", [0.0, 0.0, 0.0]),
        ("t^3", [0.0, 0.0, 0.0]),
        ("t^2", [0.0, 0.0, 2.0]),
        ("0.5 + 0.1*t^2.5", [0.5, 0.0, 0.0]),
        // (t²)^1.5 = t³
        ("(t^2)^1.5", [0.0, 0.0, 0.0]),
        // (2t)^2.5 = 2^2.5·t^2.5
        ("(2*t)^2.5", [0.0, 0.0, 0.0]),
    ];
    for (src, want) in at0 {
        let e = parse(src);
        let (f, d1, d2) = e.checked_derivatives("test", 0.0).unwrap();
        assert_eq!([f, d1, d2], *want, "{src} at t = 0");
        assert_eq!(e.eval_f64(0.0), want[0], "{src} in f64");
    }
    // and away from 0 the usual values: 0.5 + 0.1·t^2.5 at t = 0.7
    let t: f64 = 0.7;
    let (f, d1, d2) = parse("0.5 + 0.1*t^2.5").derivatives(t);
    let want = [
        0.5 + 0.1 * t.powf(2.5),
        0.25 * t.powf(1.5),
        0.375 * t.powf(0.5),
    ];
    for (got, want) in [f, d1, d2].into_iter().zip(want) {
        assert!(close(got, want, DERIV_TOL), "got {got}, want {want}");
    }
    // t^1.5: value and first derivative 0 at t = 0, the second derivative 0.75·t^(−0.5) is
    // +inf: an error that names the key, the expression and the time
    let e = parse("t^1.5");
    assert_eq!(e.eval_f64(0.0), 0.0);
    assert_eq!(num_dual::first_derivative(|x| e.eval(x), 0.0), (0.0, 0.0));
    assert_eq!(e.derivatives(0.0), (0.0, 0.0, f64::INFINITY));
    let err = e.checked_derivatives("trajectory.x", 0.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "trajectory.x = \"t^1.5\" is not finite at t = 0 s: value 0, first derivative 0, \
         second derivative inf"
    );
    // (t²)^1.25 = t^2.5: ḃ = 0 at 0, so the second derivative is 0 again
    assert_eq!(parse("(t^2)^1.25").derivatives(0.0), (0.0, 0.0, 0.0));
}

#[test]
fn non_finite_values_are_errors_naming_key_expression_and_time() {
    let e = parse("0.5 + 0.1*sqrt(t)");
    let err = e.checked_derivatives("trajectory.x", 0.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "trajectory.x = \"0.5 + 0.1*sqrt(t)\" is not finite at t = 0 s: value 0.5, first \
         derivative NaN, second derivative NaN"
    );
    // the rate of sqrt is finite for t > 0
    assert!(e.checked_derivatives("trajectory.x", 0.01).is_ok());
    let pole = parse("1/(t-0.1)");
    let err = pole.checked_value("drive.f1", 0.1).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drive.f1 = \"1/(t-0.1)\" is not finite at t = 0.1 s: value inf"
    );
    assert_eq!(
        pole.checked_value("drive.f1", 0.2).unwrap(),
        1.0 / (0.2 - 0.1)
    );
}

#[test]
fn numbers_in_messages_are_short() {
    use flexlink::expr::{Plain, Short};
    let cases: &[(f64, &str)] = &[
        (0.1, "0.1"),
        (0.30000000000000004, "0.3"),
        (-5e15, "-5e15"),
        (1e-300, "1e-300"),
        (1.234567891e-300, "1.23457e-300"),
        (123456.7, "123457"),
        (0.0, "0"),
        (f64::INFINITY, "inf"),
        (f64::NAN, "NaN"),
    ];
    for &(x, want) in cases {
        assert_eq!(Short(x).to_string(), want);
    }
    assert_eq!(
        Plain(0.30000000000000004).to_string(),
        "0.30000000000000004"
    );
    assert_eq!(Plain(1e-300).to_string(), "1e-300");
    assert_eq!(Plain(-1.5e300).to_string(), "-1.5e300");
}
