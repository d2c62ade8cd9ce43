//! The transcription tables `derivations/{base,PR,RP,RR,PP}.toml`, compiled into the crate.
//!
//! One file per block of the paper: M_base (eq. 11) and the joint rows and columns of the element
//! mass matrix of each configuration (eqs. 12–15). Each `[[entry]]` holds
//!
//! - `name`: `base.mSE` (S, E in 1..4, over (u_{2j−1}, u_{2j}, u_{2j+1}, u_{2j+2})) or
//!   `RR.mSE`, `RP.mSE`, `PR.mSE`, `PP.mSE` (S, E in 1..6, 1-based in Q_jg);
//! - `equation`: the paper's equation number;
//! - `printed`: the paper's text for the entry, as extracted (LaTeX-like);
//! - `paper`: that formula in the [formula language](super::formula), absent when the paper
//!   leaves the entry as f(…);
//! - `corrected`: the hand-derived closed form, for every α0 and β0;
//! - `same_as`: instead of `paper` and `corrected`, when the paper states the entry only as equal
//!   to its symmetric partner ("m21 = m12"): both formulas are the partner's;
//! - `cause`: why a printed formula is wrong; `note`: how a garbled extraction was read.
//!
//! Loading checks the names, the `same_as` links (a partner must be the transpose entry of the
//! same file and stated in its own right) and that each formula uses only the symbols its block
//! can depend on.

use std::collections::{BTreeMap, BTreeSet};

use serde::Deserialize;

use super::error::PaperError;
use super::formula::{Formula, Symbol};
use crate::robot::Configuration;

/// The table files, by file name: `(name, contents)`.
pub const SOURCES: [(&str, &str); 5] = [
    ("base.toml", include_str!("../../derivations/base.toml")),
    ("RR.toml", include_str!("../../derivations/RR.toml")),
    ("RP.toml", include_str!("../../derivations/RP.toml")),
    ("PR.toml", include_str!("../../derivations/PR.toml")),
    ("PP.toml", include_str!("../../derivations/PP.toml")),
];

/// Which matrix block an entry belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    /// M_base (eq. 11): rows and columns 3..6 of every configuration's M_j.
    Base,
    /// Rows and columns 1..2 of this configuration's M_j (eqs. 12–15).
    Joints(Configuration),
}

impl Block {
    /// The name prefix: `base`, `RR`, `RP`, `PR`, `PP`.
    pub fn prefix(self) -> &'static str {
        match self {
            Block::Base => "base",
            Block::Joints(Configuration::RR) => "RR",
            Block::Joints(Configuration::RP) => "RP",
            Block::Joints(Configuration::PR) => "PR",
            Block::Joints(Configuration::PP) => "PP",
        }
    }

    /// The size of the matrix the (S, E) indices run over: 4 for M_base, 6 for M_j.
    pub fn size(self) -> usize {
        match self {
            Block::Base => 4,
            Block::Joints(_) => 6,
        }
    }

    /// Where entry (S, E) (1-based) of this block sits in M_j (0-based).
    pub fn position(self, s: usize, e: usize) -> (usize, usize) {
        match self {
            Block::Base => (s + 1, e + 1),
            Block::Joints(_) => (s - 1, e - 1),
        }
    }

    /// The symbols the block's formulas may use: those M_j depends on in that configuration
    /// (M_j never depends on q1; M_base depends on m2 and le alone).
    pub fn allowed_symbols(self) -> BTreeSet<Symbol> {
        use Symbol::*;
        let u = [U(0), U(1), U(2), U(3)];
        let v: Vec<Symbol> = match self {
            Block::Base => vec![M2, Le],
            Block::Joints(Configuration::PR) => {
                [M2, Le, J, Theta2, Alpha0].into_iter().chain(u).collect()
            }
            Block::Joints(Configuration::RR) => {
                [M2, Le, J, L1, Theta2].into_iter().chain(u).collect()
            }
            Block::Joints(Configuration::RP) => [M2, Le, J, L1, L2, D2, Beta0]
                .into_iter()
                .chain(u)
                .collect(),
            Block::Joints(Configuration::PP) => vec![M2, Le, Alpha0, Beta0],
        };
        v.into_iter().collect()
    }

    fn from_prefix(p: &str) -> Option<Block> {
        Some(match p {
            "base" => Block::Base,
            "RR" => Block::Joints(Configuration::RR),
            "RP" => Block::Joints(Configuration::RP),
            "PR" => Block::Joints(Configuration::PR),
            "PP" => Block::Joints(Configuration::PP),
            _ => return None,
        })
    }
}

/// One transcribed entry, with its `same_as` link resolved.
#[derive(Clone, Debug)]
pub struct TableEntry {
    /// `base.mSE` or `<config>.mSE`.
    pub name: String,
    /// The block.
    pub block: Block,
    /// S, 1-based.
    pub row: usize,
    /// E, 1-based.
    pub col: usize,
    /// The paper's equation number.
    pub equation: String,
    /// The paper's text, as extracted.
    pub printed: String,
    /// The paper's formula, `None` where the paper gives only f(…).
    pub paper: Option<Formula>,
    /// The hand-derived closed form (any α0, β0).
    pub corrected: Formula,
    /// The partner the paper states this entry equal to, if it states it only so.
    pub same_as: Option<String>,
    /// Why the printed formula is wrong (for mismatches; for a `same_as` entry, the partner's).
    pub cause: Option<String>,
    /// How a garbled extraction was read.
    pub note: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    configuration: String,
    entry: Vec<RawEntry>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: String,
    equation: String,
    printed: String,
    paper: Option<String>,
    corrected: Option<String>,
    same_as: Option<String>,
    cause: Option<String>,
    note: Option<String>,
}

fn bad(file: &str, entry: &str, what: impl Into<String>) -> PaperError {
    PaperError::Table {
        file: file.to_string(),
        entry: entry.to_string(),
        what: what.into(),
    }
}

/// Parses `mSE` after the block prefix.
fn indices(block: Block, name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix(block.prefix())?.strip_prefix(".m")?;
    let d: Vec<usize> = rest
        .chars()
        .map(|c| c.to_digit(10).map(|d| d as usize))
        .collect::<Option<_>>()?;
    match d[..] {
        [s, e] if (1..=block.size()).contains(&s) && (1..=block.size()).contains(&e) => {
            Some((s, e))
        }
        _ => None,
    }
}

fn formula(file: &str, entry: &str, block: Block, src: &str) -> Result<Formula, PaperError> {
    let f = Formula::parse(src).map_err(|cause| PaperError::Formula {
        file: file.to_string(),
        entry: entry.to_string(),
        cause,
    })?;
    let allowed = block.allowed_symbols();
    if let Some(s) = f.symbols().into_iter().find(|s| !allowed.contains(s)) {
        return Err(bad(
            file,
            entry,
            format!("uses `{s}`, on which this block cannot depend"),
        ));
    }
    Ok(f)
}

/// Loads one table file.
pub fn load(file: &str, contents: &str) -> Result<Vec<TableEntry>, PaperError> {
    let raw: RawFile = toml::from_str(contents).map_err(|e| PaperError::Toml {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let block = Block::from_prefix(&raw.configuration).ok_or_else(|| {
        bad(
            file,
            "",
            format!("unknown configuration `{}`", raw.configuration),
        )
    })?;
    let by_name: BTreeMap<&str, &RawEntry> =
        raw.entry.iter().map(|e| (e.name.as_str(), e)).collect();
    if by_name.len() != raw.entry.len() {
        return Err(bad(file, "", "duplicate entry names"));
    }
    let mut out = Vec::with_capacity(raw.entry.len());
    for e in &raw.entry {
        let name = e.name.as_str();
        let (row, col) = indices(block, name)
            .ok_or_else(|| bad(file, name, "name is not `<block>.mSE` with S, E in range"))?;
        let (src, same_as) = match &e.same_as {
            None => (e, None),
            Some(p) => {
                if e.paper.is_some() || e.corrected.is_some() || e.cause.is_some() {
                    return Err(bad(
                        file,
                        name,
                        "`same_as` excludes `paper`, `corrected`, `cause`",
                    ));
                }
                let partner = by_name
                    .get(p.as_str())
                    .ok_or_else(|| bad(file, name, format!("`same_as` names no entry `{p}`")))?;
                if partner.same_as.is_some() || indices(block, p) != Some((col, row)) {
                    return Err(bad(
                        file,
                        name,
                        format!(
                            "`same_as = {p}` must name the transpose entry, stated in its own right"
                        ),
                    ));
                }
                (*partner, Some(p.clone()))
            }
        };
        let corrected_src = src
            .corrected
            .as_deref()
            .ok_or_else(|| bad(file, name, "no `corrected` closed form"))?;
        let paper = match &src.paper {
            Some(p) => Some(formula(file, name, block, p)?),
            None => None,
        };
        out.push(TableEntry {
            name: e.name.clone(),
            block,
            row,
            col,
            equation: e.equation.clone(),
            printed: e.printed.clone(),
            paper,
            corrected: formula(file, name, block, corrected_src)?,
            cause: match &same_as {
                Some(p) => src.cause.as_ref().map(|c| format!("as {p}: {c}")),
                None => src.cause.clone(),
            },
            same_as,
            note: e.note.clone(),
        });
    }
    Ok(out)
}

/// Every entry of every table, in [`SOURCES`] order.
pub fn tables() -> Result<Vec<TableEntry>, PaperError> {
    let mut out = Vec::new();
    for (file, contents) in SOURCES {
        out.extend(load(file, contents)?);
    }
    Ok(out)
}
