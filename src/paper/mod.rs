//! `flexlink paper-check`: every printed entry of the paper's element mass matrices (eqs. 11–15)
//! against the AD-derived matrix (SPEC §4), with the corrected closed forms.
//!
//! The paper writes the element mass matrix of link-2 element j (eqs. 9, 10) as
//!
//! ```text
//! M_j(s, e) = ∫0^le m2 (∂r/∂Q_js)·(∂r/∂Q_je) dx,   Q_jg = (q1, q2, u_{2j−1}, u_{2j}, u_{2j+1}, u_{2j+2}),
//! ```
//!
//! prints its elastic 4×4 block once as M_base (eq. 11) and, per configuration, the joint rows and
//! columns m11 … m26, m31 … m62 (PR: eq. 12, a number the text extraction lost; RP: 13; RR: 14;
//! PP: 15), some of them only as f(…). The transcription and the hand-derived closed forms are
//! data, `derivations/{base,PR,RP,RR,PP}.toml` ([`table`]), in a small formula language
//! ([`formula`]); `derivations/README.md` gives the derivation.
//!
//! [`paper_check`] evaluates each printed formula at α0 = β0 = 0, as the paper prints it, at every
//! state of [`CHECK_STATES`], and compares it with [`Model::element_mass_matrix`] (num-dual):
//! `match` when it agrees to [`MATCH_TOLERANCE`] at every state, `mismatch` otherwise, `not-given`
//! for an f(…). It also holds every corrected closed form to the same tolerance and fails (an
//! error, not a report) if one disagrees, so a printed correction is never wrong at these states;
//! the property tests (`tests/paper.rs`) check the closed forms at random states, parameters,
//! element indices and α0, β0 to 1e-12.
//!
//! # References
//! My & Bien (2020), eqs. 5–6, 9–15.

pub mod error;
pub mod formula;
pub mod table;

pub use error::PaperError;

use std::fmt::Write as _;

use serde::Serialize;

use crate::kinematics::Geometry;
use crate::model::Model;
use crate::robot::Configuration;
use formula::Symbols;
use table::{Block, TableEntry, tables};

/// Relative tolerance of `match`: |paper − M_j(S,E)| ≤ `MATCH_TOLERANCE`·max|M_j| at every check
/// state. The AD matrix is exact up to rounding (4-point Gauss–Legendre integrates the degree-6
/// integrand exactly), about 1e-15 of max|M_j|; the misprints of eqs. 11–15 move their entries by
/// 8e-3 to 0.55 of max|M_j| at these states. 1e-10 sits far from both.
pub const MATCH_TOLERANCE: f64 = 1e-10;

/// A state at which the printed formulas are compared with the AD matrix: link-2 element `j` of
/// `elements`, with generic (non-special) values of every symbol. Joint 2's coordinate is
/// `theta2` for an R joint 2 and `d2` for a P joint 2; q1 does not enter M_j but is set anyway.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckState {
    /// n: number of elements.
    pub elements: usize,
    /// j: the element (1-based).
    pub j: usize,
    /// L1 \[m\].
    pub l1: f64,
    /// L2 \[m\].
    pub l2: f64,
    /// m2 \[kg/m\].
    pub m2: f64,
    /// α0 \[rad\] (used by PR and PP).
    pub alpha0: f64,
    /// β0 \[rad\] (used by RP and PP).
    pub beta0: f64,
    /// q1 = d1 \[m\] or θ1 \[rad\].
    pub q1: f64,
    /// θ2 \[rad\] (R joint 2).
    pub theta2: f64,
    /// d2 \[m\], in \[0, L2\] (P joint 2).
    pub d2: f64,
    /// (u_{2j−1}, u_{2j}, u_{2j+1}, u_{2j+2}) \[m, rad, m, rad\]; the other nodes get small
    /// nonzero values of their own, so that a wrong element offset would show.
    pub u: [f64; 4],
}

/// The check states of [`paper_check`], at α0 = β0 = 0 as the paper prints. The first is the one
/// whose values the report shows: j = 3 of n = 5, θ2 = 0.61 rad (no multiple of π/2),
/// d2 = 0.47 m inside (0, L2), all four nodal values nonzero and unequal. The second and third
/// vary every symbol again (j = 2 of 7, the last element j = n = 4, θ2 in other quadrants).
pub const CHECK_STATES: [CheckState; 3] = [
    CheckState {
        elements: 5,
        j: 3,
        l1: 0.37,
        l2: 1.13,
        m2: 0.83,
        alpha0: 0.0,
        beta0: 0.0,
        q1: 0.29,
        theta2: 0.61,
        d2: 0.47,
        u: [0.031, -0.17, -0.052, 0.23],
    },
    CheckState {
        elements: 7,
        j: 2,
        l1: 0.53,
        l2: 0.91,
        m2: 1.37,
        alpha0: 0.0,
        beta0: 0.0,
        q1: -1.1,
        theta2: -2.2,
        d2: 0.71,
        u: [-0.024, 0.31, 0.017, -0.12],
    },
    CheckState {
        elements: 4,
        j: 4,
        l1: 0.21,
        l2: 1.62,
        m2: 0.19,
        alpha0: 0.0,
        beta0: 0.0,
        q1: 2.3,
        theta2: 1.97,
        d2: 0.12,
        u: [0.044, 0.09, -0.061, 0.27],
    },
];

impl CheckState {
    /// The model of `configuration` at this state's parameters (m1 and E·I do not enter M_j and
    /// are set to 1; no payload, damping or gravity).
    pub fn model(&self, configuration: Configuration) -> Model {
        let geometry = Geometry {
            configuration,
            l1: self.l1,
            l2: self.l2,
            alpha0: self.alpha0,
            beta0: self.beta0,
        };
        Model::new(geometry, self.elements, 1.0, self.m2, 1.0, None, None, None)
    }

    /// The full state Q (length 2n+4) for `model` (from [`CheckState::model`]).
    pub fn q(&self, model: &Model) -> Vec<f64> {
        let q2 = match model.configuration().joint2() {
            crate::robot::JointKind::Revolute => self.theta2,
            crate::robot::JointKind::Prismatic => self.d2,
        };
        let mut q = vec![self.q1, q2];
        q.extend((0..2 * self.elements + 2).map(|k| {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sign * (0.007 + 0.0013 * k as f64)
        }));
        let o = 2 * self.j;
        if let Some(slot) = q.get_mut(o..o + 4) {
            slot.copy_from_slice(&self.u);
        }
        q
    }

    /// M_j by AD and the formula symbols of element j, for `configuration`; `None` when `j` is
    /// not an element of the model.
    pub fn evaluate(
        &self,
        configuration: Configuration,
    ) -> Option<(Symbols, nalgebra::SMatrix<f64, 6, 6>)> {
        let model = self.model(configuration);
        let q = self.q(&model);
        let symbols = Symbols::from_model(&model, self.j, &q)?;
        Some((symbols, model.element_mass_matrix(self.j, &q)))
    }
}

/// How a printed entry compares with the AD matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Equal to [`MATCH_TOLERANCE`] at every check state.
    Match,
    /// Different at some check state.
    Mismatch,
    /// The paper leaves the entry as f(…).
    NotGiven,
}

impl Status {
    /// `match`, `mismatch`, `not-given`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Match => "match",
            Status::Mismatch => "mismatch",
            Status::NotGiven => "not-given",
        }
    }
}

/// One line of the report (serialized as one JSON object of `paper-check --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entry {
    /// `base.mSE` (S, E in 1..4) or `RR.mSE`, `RP.mSE`, `PR.mSE`, `PP.mSE` (S, E in 1..6, in Q_jg).
    pub name: String,
    /// The paper's equation number.
    pub equation: String,
    /// The comparison's outcome.
    pub status: Status,
    /// The paper's text for the entry, as extracted (LaTeX-like).
    pub paper_formula: String,
    /// The paper's formula in the formula language (the partner's for "m21 = m12"); `None` for
    /// f(…).
    pub paper_expression: Option<String>,
    /// The paper's formula at the first check state; `None` for f(…).
    pub paper_value: Option<f64>,
    /// M_j(S, E) by AD at the first check state (for `base.*`, from the RR matrix; the block is
    /// the same in every configuration).
    pub derived_value: f64,
    /// The largest |paper − AD| / max|M_j| over the check states; `None` for f(…).
    pub relative_error: Option<f64>,
    /// The correct closed form (any α0, β0), for a `mismatch` and a `not-given`; `None` for a
    /// `match`.
    pub corrected_formula: Option<String>,
    /// The likely cause of a `mismatch`.
    pub cause: Option<String>,
    /// How a garbled extraction was read, where it was.
    pub note: Option<String>,
}

/// The configurations whose M_j an entry of `block` lives in.
fn configurations(block: Block) -> Vec<Configuration> {
    match block {
        Block::Base => Configuration::ALL.to_vec(),
        Block::Joints(c) => vec![c],
    }
}

/// `a` or `b`, whichever is larger; NaN wins.
fn worst(a: f64, b: f64) -> f64 {
    if b.is_nan() || b > a { b } else { a }
}

/// Compares one table entry with the AD matrices at every check state.
fn check_entry(
    t: &TableEntry,
    evals: &[Vec<(Configuration, Symbols, nalgebra::SMatrix<f64, 6, 6>)>],
) -> Result<Entry, PaperError> {
    let (r, c) = t.block.position(t.row, t.col);
    let wanted = configurations(t.block);
    let mut paper_err = 0.0f64;
    let mut corrected_err = 0.0f64;
    let mut first: Option<(Option<f64>, f64)> = None;
    for state in evals {
        for (_, sym, m) in state.iter().filter(|(conf, ..)| wanted.contains(conf)) {
            let scale = m.amax().max(f64::MIN_POSITIVE);
            let ad = m[(r, c)];
            corrected_err = worst(corrected_err, (t.corrected.eval(sym) - ad).abs() / scale);
            let pv = t.paper.as_ref().map(|p| p.eval(sym));
            if let Some(p) = pv {
                paper_err = worst(paper_err, (p - ad).abs() / scale);
            }
            first.get_or_insert((pv, ad));
        }
    }
    let Some((paper_value, derived_value)) = first else {
        return Err(PaperError::Table {
            file: String::new(),
            entry: t.name.clone(),
            what: "no check state evaluates this block".into(),
        });
    };
    // NaN fails (`worst` lets a NaN through).
    if corrected_err.is_nan() || corrected_err > MATCH_TOLERANCE {
        return Err(PaperError::Derivation {
            name: t.name.clone(),
            relative_error: corrected_err,
        });
    }
    let status = match &t.paper {
        None => Status::NotGiven,
        Some(_) if paper_err <= MATCH_TOLERANCE => Status::Match, // false for NaN
        Some(_) => Status::Mismatch,
    };
    Ok(Entry {
        name: t.name.clone(),
        equation: t.equation.clone(),
        status,
        paper_formula: t.printed.clone(),
        paper_expression: t.paper.as_ref().map(|p| p.source().to_string()),
        paper_value,
        derived_value,
        relative_error: t.paper.as_ref().map(|_| paper_err),
        corrected_formula: (status != Status::Match).then(|| t.corrected.source().to_string()),
        cause: if status == Status::Mismatch {
            Some(
                t.cause
                    .clone()
                    .unwrap_or_else(|| "differs from the AD matrix (no cause recorded)".into()),
            )
        } else {
            None
        },
        note: t.note.clone(),
    })
}

/// Every printed entry of eqs. 11–15 against the AD element matrix, in table order (M_base, then
/// RR, RP, PR, PP), at α0 = β0 = 0 and the [`CHECK_STATES`].
///
/// # Errors
/// [`PaperError`] if a table does not load or a corrected closed form disagrees with the AD
/// matrix (both are defects of the tables that the test suite rules out).
pub fn paper_check() -> Result<Vec<Entry>, PaperError> {
    let entries = tables()?;
    let evals = CHECK_STATES
        .iter()
        .map(|s| {
            Configuration::ALL
                .iter()
                .map(|&c| {
                    s.evaluate(c)
                        .map(|(sym, m)| (c, sym, m))
                        .ok_or(PaperError::State {
                            j: s.j,
                            elements: s.elements,
                        })
                })
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()?;
    entries.iter().map(|t| check_entry(t, &evals)).collect()
}

/// (match, mismatch, not-given) counts.
pub fn counts(entries: &[Entry]) -> (usize, usize, usize) {
    let n = |s: Status| entries.iter().filter(|e| e.status == s).count();
    (n(Status::Match), n(Status::Mismatch), n(Status::NotGiven))
}

fn value(v: Option<f64>) -> String {
    v.map_or_else(|| "f(…)".to_string(), |x| format!("{x:.9e}"))
}

/// The human-readable report of `paper-check`: one line per entry, and under each `mismatch` or
/// `not-given` the printed text, the corrected formula and the cause.
pub fn report_text(entries: &[Entry]) -> String {
    let s = &CHECK_STATES[0];
    let mut out = String::new();
    let _ = writeln!(
        out,
        "paper-check: My & Bien (2020) eqs. 11-15 against the AD element mass matrix M_j"
    );
    let _ = writeln!(
        out,
        "printed formulas at alpha0 = beta0 = 0; {} check states, values shown at the first:",
        CHECK_STATES.len()
    );
    let _ = writeln!(
        out,
        "  n = {}, j = {}, L1 = {} m, L2 = {} m, m2 = {} kg/m, theta2 = {} rad, d2 = {} m, \
         (u{{2j-1}}, u{{2j}}, u{{2j+1}}, u{{2j+2}}) = ({}, {}, {}, {})",
        s.elements, s.j, s.l1, s.l2, s.m2, s.theta2, s.d2, s.u[0], s.u[1], s.u[2], s.u[3]
    );
    let _ = writeln!(
        out,
        "match: |paper - M_j(S,E)| <= {MATCH_TOLERANCE:e} * max|M_j| at every state \
         (eq. 12 is the PR block, whose number the text lost)"
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<9} {:>3}  {:<9}  {:>16}  {:>16}",
        "entry", "eq.", "status", "paper", "derived (AD)"
    );
    for e in entries {
        let _ = writeln!(
            out,
            "{:<9} {:>3}  {:<9}  {:>16}  {:>16}",
            e.name,
            e.equation,
            e.status.as_str(),
            value(e.paper_value),
            format!("{:.9e}", e.derived_value)
        );
        if e.status != Status::Match {
            let _ = writeln!(out, "    printed:   {}", e.paper_formula);
            if let Some(c) = &e.corrected_formula {
                let _ = writeln!(out, "    corrected: {c}");
            }
            if let Some(c) = &e.cause {
                let _ = writeln!(out, "    cause:     {c}");
            }
        }
        if let Some(n) = &e.note {
            let _ = writeln!(out, "    note:      {n}");
        }
    }
    let (m, x, g) = counts(entries);
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{} entries: {m} match, {x} mismatch, {g} not-given",
        entries.len()
    );
    out
}

/// A markdown table cell: a code span with `|` escaped.
fn cell(s: &str) -> String {
    format!("`{}`", s.replace('|', "\\|"))
}

/// The errata of eqs. 11–15 as markdown: a table of the `mismatch` entries (entry, eq., paper,
/// correct, cause) and one of the `not-given` entries with their closed forms.
pub fn errata_markdown(entries: &[Entry]) -> String {
    let mut out = String::new();
    let (m, x, g) = counts(entries);
    let _ = writeln!(
        out,
        "Errata of My & Bien (2020), element mass matrices (eqs. 11-15), from `flexlink paper-check`: \
         {} printed entries, {m} match, {x} mismatch, {g} not-given. Formulas in the notation of \
         `derivations/README.md`; \"correct\" holds for any alpha0, beta0 (the paper prints at 0).",
        entries.len()
    );
    let _ = writeln!(out);
    let _ = writeln!(out, "| entry | eq. | paper | correct | cause |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for e in entries.iter().filter(|e| e.status == Status::Mismatch) {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} |",
            e.name,
            e.equation,
            cell(&e.paper_formula),
            cell(e.corrected_formula.as_deref().unwrap_or("")),
            e.cause.as_deref().unwrap_or("").replace('|', "\\|")
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "Entries the paper leaves as f(…), with their closed forms:"
    );
    let _ = writeln!(out);
    let _ = writeln!(out, "| entry | eq. | paper | closed form |");
    let _ = writeln!(out, "|---|---|---|---|");
    for e in entries.iter().filter(|e| e.status == Status::NotGiven) {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} |",
            e.name,
            e.equation,
            cell(&e.paper_formula),
            cell(e.corrected_formula.as_deref().unwrap_or(""))
        );
    }
    out
}
