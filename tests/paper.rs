//! The corrected closed forms of `derivations/*.toml` against the AD element mass matrix, and the
//! statuses of `paper-check` (SPEC §4; paper eqs. 9–15).
//!
//! - `closed_forms_equal_ad_matrix`: every entry of M_j, for all four configurations, equals its
//!   closed form at random states, parameters, n, j, α0 and β0, to [`PROPERTY_TOLERANCE`];
//! - `every_coefficient_is_pinned`: changing any one number literal of any closed form (by a
//!   relative 1e-6, or its sign) breaks that equality at a fixed set of generic states, so no
//!   coefficient of a closed form can be wrong and the property test still pass;
//! - the statuses agree entry by entry with the independent SymPy derivation recorded in
//!   `derivations/README.md`.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use flexlink::paper::formula::{Formula, Symbols};
use flexlink::paper::table::{Block, TableEntry, load, tables};
use flexlink::paper::{CheckState, Status, counts, paper_check};
use flexlink::robot::Configuration;
use nalgebra::SMatrix;
use proptest::prelude::*;

/// Closed form vs AD: |closed form − M_j(S,E)| ≤ `PROPERTY_TOLERANCE`·max|M_j|. Both are exact
/// up to rounding of sums of O(10) terms no larger than a few max|M_j|: 20 000 cases of the
/// strategy stay below 3e-15 (about 14 ε); 1e-12 leaves two and a half decades above that.
const PROPERTY_TOLERANCE: f64 = 1e-12;

/// The relative change of a literal in the mutation test.
const MUTATION: f64 = 1e-6;

/// The property test's fixed seed (`PROPTEST_RNG_SEED` overrides it), so every run draws the same
/// cases unless asked otherwise.
const SEED: u64 = 2020_0611;

/// Proptest settings: `PROPTEST_CASES` cases (default 64), seeded, no regression files.
fn proptest_config() -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok();
    ProptestConfig {
        cases: env("PROPTEST_CASES")
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            env("PROPTEST_RNG_SEED")
                .and_then(|s| s.parse().ok())
                .unwrap_or(SEED),
        ),
        ..ProptestConfig::default()
    }
}

/// The closed form that covers position (r, c) (0-based) of `configuration`'s M_j: the
/// configuration's table for the joint rows and columns, M_base for the elastic block.
fn closed_form(
    entries: &[TableEntry],
    configuration: Configuration,
    r: usize,
    c: usize,
) -> Vec<&TableEntry> {
    entries
        .iter()
        .filter(|t| match t.block {
            Block::Base => r >= 2 && c >= 2 && t.block.position(t.row, t.col) == (r, c),
            Block::Joints(k) => k == configuration && t.block.position(t.row, t.col) == (r, c),
        })
        .collect()
}

/// Largest |f − M_j(S,E)| / max|M_j| of `f` at `(symbols, m)`.
fn rel(f: &Formula, t: &TableEntry, sym: &Symbols, m: &SMatrix<f64, 6, 6>) -> f64 {
    let (r, c) = t.block.position(t.row, t.col);
    let e = (f.eval(sym) - m[(r, c)]).abs() / m.amax();
    if e.is_nan() { f64::INFINITY } else { e }
}

fn configurations(block: Block) -> Vec<Configuration> {
    match block {
        Block::Base => Configuration::ALL.to_vec(),
        Block::Joints(c) => vec![c],
    }
}

/// Random configuration, n ∈ 1..8, j ∈ 1..=n, parameters, α0, β0 and a state.
fn case_strategy() -> impl Strategy<Value = (Configuration, CheckState)> {
    (
        0usize..4,
        1usize..8,
        (0.05f64..2.0, 0.2f64..3.0, 0.01f64..3.0),
        (-PI..PI, -PI..PI),
        (-3.0f64..3.0, -3.2f64..3.2, 0.0f64..=1.0),
        (-0.3f64..0.3, -1.5f64..1.5, -0.3f64..0.3, -1.5f64..1.5),
    )
        .prop_flat_map(|(c, n, p, a, q, u)| (Just((c, n, p, a, q, u)), 1..=n))
        .prop_map(
            |((c, n, (l1, l2, m2), (alpha0, beta0), (q1, theta2, d2), u), j)| {
                (
                    Configuration::ALL[c],
                    CheckState {
                        elements: n,
                        j,
                        l1,
                        l2,
                        m2,
                        alpha0,
                        beta0,
                        q1,
                        theta2,
                        d2: d2 * l2,
                        u: [u.0 * l2, u.1, u.2 * l2, u.3],
                    },
                )
            },
        )
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Every one of the 36 entries of M_j equals its closed form, in every configuration, at
    /// random states, parameters, element indices and α0, β0 (the closed forms cover both).
    #[test]
    fn closed_forms_equal_ad_matrix((configuration, state) in case_strategy()) {
        let entries = tables().unwrap();
        let (sym, m) = state.evaluate(configuration).unwrap();
        for r in 0..6 {
            for c in 0..6 {
                let cover = closed_form(&entries, configuration, r, c);
                prop_assert_eq!(cover.len(), 1, "({}, {}) of {:?}", r + 1, c + 1, configuration);
                let t = cover[0];
                let e = rel(&t.corrected, t, &sym, &m);
                prop_assert!(
                    e <= PROPERTY_TOLERANCE,
                    "{}: {} vs AD {} (rel. {e:e}) at {:?}",
                    t.name, t.corrected.eval(&sym), m[(r, c)], state
                );
            }
        }
    }
}

/// Generic states with nonzero α0 and β0, j ≥ 2 and le ≠ 1, at which every mutant must fail.
fn mutation_states() -> Vec<CheckState> {
    vec![
        CheckState {
            elements: 5,
            j: 3,
            l1: 0.37,
            l2: 1.13,
            m2: 0.83,
            alpha0: 0.41,
            beta0: -0.77,
            q1: 0.29,
            theta2: 0.61,
            d2: 0.47,
            u: [0.031, -0.17, -0.052, 0.23],
        },
        CheckState {
            elements: 3,
            j: 2,
            l1: 1.31,
            l2: 2.57,
            m2: 1.9,
            alpha0: -1.2,
            beta0: 2.3,
            q1: -0.4,
            theta2: -2.6,
            d2: 1.94,
            u: [-0.21, 0.43, 0.12, -0.38],
        },
    ]
}

/// Changing any one number literal of any corrected closed form — by a relative `MUTATION`, or
/// its sign — makes the closed form disagree with the AD matrix by more than
/// `PROPERTY_TOLERANCE` at one of the mutation states, i.e. makes
/// `closed_forms_equal_ad_matrix` fail there. The unchanged forms pass at the same states.
#[test]
fn every_coefficient_is_pinned() {
    let entries = tables().unwrap();
    let evals: Vec<Vec<(Configuration, Symbols, SMatrix<f64, 6, 6>)>> = mutation_states()
        .iter()
        .map(|s| {
            Configuration::ALL
                .iter()
                .map(|&c| {
                    let (sym, m) = s.evaluate(c).unwrap();
                    (c, sym, m)
                })
                .collect()
        })
        .collect();
    let worst = |f: &Formula, t: &TableEntry| -> f64 {
        let wanted = configurations(t.block);
        evals
            .iter()
            .flatten()
            .filter(|(c, ..)| wanted.contains(c))
            .map(|(_, sym, m)| rel(f, t, sym, m))
            .fold(0.0, f64::max)
    };
    let mut mutants = 0;
    for t in entries.iter().filter(|t| t.same_as.is_none()) {
        let e = worst(&t.corrected, t);
        assert!(e <= PROPERTY_TOLERANCE, "{} itself is off by {e:e}", t.name);
        for (k, &v) in t.corrected.literals().iter().enumerate() {
            let mut changed = vec![v * (1.0 + MUTATION) + MUTATION];
            if v != 0.0 {
                changed.push(-v);
            }
            for w in changed {
                let mutant = t.corrected.with_literal(k, w).unwrap();
                let e = worst(&mutant, t);
                assert!(
                    e > PROPERTY_TOLERANCE,
                    "{}: literal #{k} = {v} changed to {w} goes unnoticed (rel. {e:e}) in {}",
                    t.name,
                    t.corrected
                );
                mutants += 1;
            }
        }
    }
    assert!(mutants > 300, "only {mutants} mutants");
}

/// The tables load, each (S, E) is stated once, and each file is the block of its equation.
#[test]
fn tables_cover_the_printed_blocks() {
    let entries = tables().unwrap();
    let eq = |b: Block| match b {
        Block::Base => "11",
        Block::Joints(Configuration::PR) => "12",
        Block::Joints(Configuration::RP) => "13",
        Block::Joints(Configuration::RR) => "14",
        Block::Joints(Configuration::PP) => "15",
    };
    let mut blocks = vec![Block::Base];
    blocks.extend(Configuration::ALL.map(Block::Joints));
    for b in blocks {
        let mine: Vec<_> = entries.iter().filter(|t| t.block == b).collect();
        let got: BTreeSet<(usize, usize)> = mine.iter().map(|t| (t.row, t.col)).collect();
        let want: BTreeSet<(usize, usize)> = match b {
            Block::Base => (1..=4).flat_map(|s| (1..=4).map(move |e| (s, e))).collect(),
            Block::Joints(_) => (1..=6)
                .flat_map(|s| (1..=6).map(move |e| (s, e)))
                .filter(|&(s, e)| s <= 2 || e <= 2)
                .collect(),
        };
        assert_eq!(got, want, "{}", b.prefix());
        assert_eq!(mine.len(), want.len(), "{}: duplicates", b.prefix());
        for t in mine {
            assert_eq!(t.name, format!("{}.m{}{}", b.prefix(), t.row, t.col));
            assert_eq!(t.equation, eq(b), "{}", t.name);
            assert!(t.printed.contains('m') || b == Block::Base, "{}", t.name);
        }
    }
}

/// The statuses, entry by entry, as an independent SymPy derivation (eq. 9 integrated
/// symbolically from the SPEC §1 kinematics, outside this project; derivations/README.md) has
/// them: 78 match, 13 mismatch, 5 not-given.
#[test]
fn statuses_agree_with_the_symbolic_derivation() {
    let entries = paper_check().unwrap();
    let mismatch: BTreeSet<&str> = [
        "base.m34", "PR.m14", "PR.m16", "PR.m41", "PR.m61", "RP.m12", "RP.m21", "RP.m13", "RP.m31",
        "RP.m14", "RP.m41", "RP.m15", "RP.m51",
    ]
    .into();
    let not_given: BTreeSet<&str> = ["RP.m11", "RR.m11", "RR.m12", "RR.m21", "RR.m22"].into();
    assert_eq!(entries.len(), 96);
    for e in &entries {
        let want = if mismatch.contains(e.name.as_str()) {
            Status::Mismatch
        } else if not_given.contains(e.name.as_str()) {
            Status::NotGiven
        } else {
            Status::Match
        };
        assert_eq!(e.status, want, "{}", e.name);
    }
    assert_eq!(counts(&entries), (78, 13, 5));
}

/// Every mismatch carries a correction and a cause, every f(…) a closed form and no paper value,
/// every match neither; no table records a cause for an entry that matches.
#[test]
fn report_fields_follow_the_status() {
    for e in paper_check().unwrap() {
        match e.status {
            Status::Match => {
                assert!(
                    e.corrected_formula.is_none() && e.cause.is_none(),
                    "{}",
                    e.name
                );
                assert!(e.paper_value.is_some(), "{}", e.name);
            }
            Status::Mismatch => {
                assert!(e.corrected_formula.is_some(), "{}", e.name);
                let cause = e.cause.as_deref().unwrap();
                assert!(!cause.contains("no cause recorded"), "{}", e.name);
                assert!(e.relative_error.unwrap() > 1e-4, "{}", e.name);
            }
            Status::NotGiven => {
                assert!(
                    e.corrected_formula.is_some() && e.cause.is_none(),
                    "{}",
                    e.name
                );
                assert!(
                    e.paper_value.is_none() && e.paper_expression.is_none(),
                    "{}",
                    e.name
                );
                // f(…), or stated as a partner that is ("m21 = m12").
                let partner = e.paper_formula.contains("= m_{");
                assert!(e.paper_formula.contains("f(") || partner, "{}", e.name);
            }
        }
    }
    let stale: Vec<String> = tables()
        .unwrap()
        .into_iter()
        .filter(|t| t.cause.is_some())
        .map(|t| t.name)
        .filter(|n| {
            paper_check()
                .unwrap()
                .iter()
                .any(|e| &e.name == n && e.status != Status::Mismatch)
        })
        .collect();
    assert!(stale.is_empty(), "causes on matching entries: {stale:?}");
}

/// `--json` is a list of objects with `name` and a lowercase `status`.
#[test]
fn json_has_name_and_status() {
    let v = serde_json::to_value(paper_check().unwrap()).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 96);
    for o in list {
        assert!(o["name"].is_string());
        let s = o["status"].as_str().unwrap();
        assert!(["match", "mismatch", "not-given"].contains(&s), "{s}");
    }
}

/// The text report lists every entry and ends with the counts.
#[test]
fn text_report_lists_every_entry() {
    let entries = paper_check().unwrap();
    let text = flexlink::paper::report_text(&entries);
    for e in &entries {
        assert!(
            text.lines()
                .any(|l| l.split_whitespace().next() == Some(e.name.as_str())),
            "{}",
            e.name
        );
    }
    assert!(
        text.trim_end()
            .ends_with("96 entries: 78 match, 13 mismatch, 5 not-given")
    );
}

/// A malformed table is an error that names the file and the entry, never a panic.
#[test]
fn bad_tables_are_errors() {
    let head = "configuration = \"PR\"\n[[entry]]\nname = \"PR.m21\"\nequation = \"12\"\nprinted = \"x\"\n";
    let cases = [
        (
            format!("{head}corrected = \"m2*le*d2\"\n"),
            "uses `d2`, on which this block cannot depend",
        ),
        (format!("{head}same_as = \"PR.m13\"\n"), "same_as"),
        (format!("{head}corrected = \"m2*\"\n"), "expected"),
        (
            format!("{head}corrected = \"1\"\ncolour = 3\n"),
            "unknown field",
        ),
        (format!("{head}paper = \"1\"\n"), "no `corrected`"),
        (
            head.replace("PR.m21", "PR.m71") + "corrected = \"1\"\n",
            "name is not",
        ),
    ];
    for (src, want) in cases {
        let err = load("PR.toml", &src).unwrap_err().to_string();
        assert!(err.contains(want), "{err}");
        assert!(err.starts_with("derivations/PR.toml"), "{err}");
    }
}
