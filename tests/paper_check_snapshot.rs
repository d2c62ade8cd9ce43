//! The `paper-check` report pinned as a JSON snapshot (per entry: name, equation, status, the
//! paper's and the derived value, the relative error), and the errata table
//! `derivations/errata.md` (the corrected formulas and causes) held equal to what the report
//! generates.
//!
//! Values are rounded before snapshotting: to 9 significant digits (the relative error to 3),
//! with |v| < 1e-12 (the rounding noise of entries that are exactly zero) as 0, and the relative
//! error of a match shown only as below the tolerance, so that the snapshot does not depend on
//! the last bits of f64 arithmetic.

use flexlink::paper::{Entry, MATCH_TOLERANCE, errata_markdown, paper_check};
use serde_json::{Value, json};

/// `x` to `digits` significant digits; |x| < 1e-12 as 0.
fn round(x: f64, digits: usize) -> Value {
    if x.abs() < 1e-12 {
        return Value::from(0.0);
    }
    let r: f64 = format!("{x:.*e}", digits - 1).parse().unwrap_or(x);
    Value::from(r)
}

fn summary(e: &Entry) -> Value {
    let relative_error = match e.relative_error {
        None => Value::Null,
        Some(x) if x <= MATCH_TOLERANCE => Value::from(format!("<= {MATCH_TOLERANCE:e}")),
        Some(x) => round(x, 3),
    };
    json!({
        "name": e.name,
        "equation": e.equation,
        "status": e.status,
        "paper_value": e.paper_value.map_or(Value::Null, |v| round(v, 9)),
        "derived_value": round(e.derived_value, 9),
        "relative_error": relative_error,
    })
}

#[test]
fn paper_check_report() {
    let entries = paper_check().unwrap();
    let json: Vec<Value> = entries.iter().map(summary).collect();
    insta::assert_json_snapshot!("paper_check", json);
}

/// `derivations/errata.md` is the generated errata table. To regenerate it after a change of the
/// tables: `FLEXLINK_BLESS=1 cargo test --test paper_check_snapshot`.
#[test]
fn errata_file_is_current() {
    let want = errata_markdown(&paper_check().unwrap());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/derivations/errata.md");
    if std::env::var_os("FLEXLINK_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
    }
    let got = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        got == want,
        "derivations/errata.md is stale; regenerate it with \
         FLEXLINK_BLESS=1 cargo test --test paper_check_snapshot\n--- generated:\n{want}"
    );
}
