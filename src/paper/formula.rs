//! The formula language of the `derivations/*.toml` tables: the paper's printed entries and their
//! corrected closed forms, as data that can be evaluated, listed and mutated.
//!
//! The grammar, tokenizer, parser and evaluator are those of [`crate::expr`] (one parser for
//! both languages); a formula has the [`Symbol`]s where an expression has `t`:
//!
//! ```text
//! variable := m2 | le | j | L1 | L2 | d2 | theta2 | alpha0 | beta0
//!           | u{2j-1} | u{2j} | u{2j+1} | u{2j+2}
//! ```
//!
//! and no named constant (no `pi`). The functions are the expression language's (the tables use
//! `sin` and `cos`). There is no implicit multiplication (`m2*le`, not `m2 le`); numbers are
//! decimal with an optional exponent. Nothing is folded: every number literal is a coefficient
//! that [`Formula::with_literal`] can change, which is how the tests show that each coefficient
//! of a closed form is pinned down.
//!
//! # References
//! My & Bien (2020), eqs. 6, 9–15 (the symbols).

use std::collections::BTreeSet;
use std::fmt;

use crate::expr::{ExprError, Leaf, Node, Vocabulary, parse_in};
use crate::kinematics::Geometry;
use crate::model::Model;
use crate::robot::JointKind;

/// How deeply the parser may recurse in a formula (each parenthesis, call, sign or exponent
/// costs one or two levels). It bounds the depth of the formula tree, so evaluation and drop
/// cannot overflow the stack; the tables' formulas nest a few levels.
pub const MAX_NESTING: usize = 64;

/// A symbol of the element mass matrix formulas (paper eqs. 9–15).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Symbol {
    /// `m2`: mass per length of link 2 \[kg/m\].
    M2,
    /// `le`: element length L2/n \[m\].
    Le,
    /// `j`: the element index, 1 ≤ j ≤ n.
    J,
    /// `L1`: length of link 1 \[m\].
    L1,
    /// `L2`: length of link 2 \[m\].
    L2,
    /// `d2`: joint coordinate of a P joint 2 \[m\].
    D2,
    /// `theta2`: joint coordinate of an R joint 2 \[rad\].
    Theta2,
    /// `alpha0`: fixed angle of link 1 for a P joint 1 \[rad\].
    Alpha0,
    /// `beta0`: fixed angle between X1 and X2 for a P joint 2 \[rad\].
    Beta0,
    /// `u{2j-1}`, `u{2j}`, `u{2j+1}`, `u{2j+2}`: the nodal values of element j (index 0..4)
    /// \[m, rad, m, rad\].
    U(usize),
}

impl Symbol {
    /// Every symbol, in the order of [`Symbol`]'s variants.
    pub const ALL: [Symbol; 13] = [
        Symbol::M2,
        Symbol::Le,
        Symbol::J,
        Symbol::L1,
        Symbol::L2,
        Symbol::D2,
        Symbol::Theta2,
        Symbol::Alpha0,
        Symbol::Beta0,
        Symbol::U(0),
        Symbol::U(1),
        Symbol::U(2),
        Symbol::U(3),
    ];

    /// The symbol's name in the formula language.
    pub fn name(self) -> &'static str {
        match self {
            Symbol::M2 => "m2",
            Symbol::Le => "le",
            Symbol::J => "j",
            Symbol::L1 => "L1",
            Symbol::L2 => "L2",
            Symbol::D2 => "d2",
            Symbol::Theta2 => "theta2",
            Symbol::Alpha0 => "alpha0",
            Symbol::Beta0 => "beta0",
            Symbol::U(0) => "u{2j-1}",
            Symbol::U(1) => "u{2j}",
            Symbol::U(2) => "u{2j+1}",
            Symbol::U(_) => "u{2j+2}",
        }
    }

    fn from_name(name: &str) -> Option<Symbol> {
        Symbol::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl fmt::Display for Symbol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Values of the symbols at one state of one element.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbols {
    /// m2: mass per length of link 2 \[kg/m\].
    pub m2: f64,
    /// le: element length \[m\].
    pub le: f64,
    /// j: element index (1-based), as a number.
    pub j: f64,
    /// L1: length of link 1 \[m\].
    pub l1: f64,
    /// L2: length of link 2 \[m\].
    pub l2: f64,
    /// d2 \[m\] (0 unless joint 2 is prismatic).
    pub d2: f64,
    /// θ2 \[rad\] (0 unless joint 2 is revolute).
    pub theta2: f64,
    /// α0 \[rad\] (0 unless joint 1 is prismatic).
    pub alpha0: f64,
    /// β0 \[rad\] (0 unless joint 2 is prismatic).
    pub beta0: f64,
    /// (u_{2j−1}, u_{2j}, u_{2j+1}, u_{2j+2}) \[m, rad, m, rad\].
    pub u: [f64; 4],
}

impl Symbols {
    /// The symbols of element `j` (1-based) of `model` at the full state `q` (length
    /// [`Model::dofs`]); `None` when `j` is not in 1..=n or `q` has the wrong length.
    pub fn from_model(model: &Model, j: usize, q: &[f64]) -> Option<Symbols> {
        if j == 0 || j > model.elements || q.len() != model.dofs() {
            return None;
        }
        let g: &Geometry = &model.geometry;
        let c = g.configuration;
        let (p1, p2) = (
            c.joint1() == JointKind::Prismatic,
            c.joint2() == JointKind::Prismatic,
        );
        let o = 2 * j;
        Some(Symbols {
            m2: model.m2,
            le: model.element_length(),
            j: j as f64,
            l1: g.l1,
            l2: g.l2,
            d2: if p2 { q[1] } else { 0.0 },
            theta2: if p2 { 0.0 } else { q[1] },
            alpha0: if p1 { g.alpha0 } else { 0.0 },
            beta0: if p2 { g.beta0 } else { 0.0 },
            u: [q[o], q[o + 1], q[o + 2], q[o + 3]],
        })
    }

    /// The value of one symbol.
    pub fn get(&self, s: Symbol) -> f64 {
        match s {
            Symbol::M2 => self.m2,
            Symbol::Le => self.le,
            Symbol::J => self.j,
            Symbol::L1 => self.l1,
            Symbol::L2 => self.l2,
            Symbol::D2 => self.d2,
            Symbol::Theta2 => self.theta2,
            Symbol::Alpha0 => self.alpha0,
            Symbol::Beta0 => self.beta0,
            Symbol::U(k) => self.u.get(k).copied().unwrap_or(f64::NAN),
        }
    }
}

/// Why a formula failed to parse: the errors of the shared grammar ([`crate::expr`]), with
/// 1-based character columns.
pub type FormulaError = ExprError;

/// The vocabulary of formulas: the [`Symbol`]s, no constants, every number literal kept.
struct FormulaVocabulary;

impl Vocabulary for FormulaVocabulary {
    type Var = Symbol;
    fn lookup(name: &str) -> Option<Leaf<Symbol>> {
        Symbol::from_name(name).map(Leaf::Var)
    }
    const KNOWN: &'static str = "the symbols are m2, le, j, L1, L2, d2, theta2, alpha0, beta0, \
                                 u{2j-1}, u{2j}, u{2j+1}, u{2j+2}";
    const OPERAND: &'static str = "a number, a symbol, a function or `(`";
    const MAX_NESTING: usize = MAX_NESTING;
    const FOLD: bool = false;
    const BRACED: bool = true;
}

/// A parsed formula: its source text and its tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Formula {
    source: String,
    root: Node<Symbol>,
}

impl Formula {
    /// Parses `src` (grammar in the module docs).
    ///
    /// # Errors
    /// [`FormulaError`] naming the problem and its column.
    pub fn parse(src: &str) -> Result<Formula, FormulaError> {
        Ok(Formula {
            source: src.to_string(),
            root: parse_in::<FormulaVocabulary>(src)?,
        })
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The value at `s`.
    pub fn eval(&self, s: &Symbols) -> f64 {
        self.root.eval(&|k| s.get(k))
    }

    /// The symbols the formula uses.
    pub fn symbols(&self) -> BTreeSet<Symbol> {
        let mut out = BTreeSet::new();
        self.root.visit(&mut |n| {
            if let Node::Var(s) = n {
                out.insert(*s);
            }
        });
        out
    }

    /// The number literals (coefficients and exponents), in source order.
    pub fn literals(&self) -> Vec<f64> {
        let mut out = Vec::new();
        self.root.visit(&mut |n| {
            if let Node::Num(v) = n {
                out.push(*v);
            }
        });
        out
    }

    /// This formula with its `k`-th number literal (0-based, as in [`Formula::literals`])
    /// replaced by `value`: a one-coefficient mutant. `None` if there is no such literal. The
    /// source text is kept, with a note of the change.
    pub fn with_literal(&self, k: usize, value: f64) -> Option<Formula> {
        let mut root = self.root.clone();
        let mut left = k;
        root.replace_literal(&mut left, value).then(|| Formula {
            source: format!("{} [literal #{k} := {value}]", self.source),
            root,
        })
    }
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at() -> Symbols {
        Symbols {
            m2: 2.0,
            le: 0.5,
            j: 3.0,
            l1: 0.7,
            l2: 1.5,
            d2: 0.4,
            theta2: 0.3,
            alpha0: 0.1,
            beta0: -0.2,
            u: [0.01, 0.02, 0.03, 0.04],
        }
    }

    #[test]
    fn precedence_and_symbols() {
        let f = Formula::parse("-1/12*m2*le^2*(5*j - 2) + 2^3^0 + cos(alpha0 + theta2)").unwrap();
        let want = -(2.0 * 0.25 * 13.0) / 12.0 + 2.0 + 0.4f64.cos();
        assert!((f.eval(&at()) - want).abs() < 1e-15);
        let f = Formula::parse("u{2j-1} - u{2j} * u{2j+1} / u{2j+2}").unwrap();
        assert!((f.eval(&at()) - (0.01 - 0.02 * 0.03 / 0.04)).abs() < 1e-16);
        assert_eq!(f.symbols().len(), 4);
        assert_eq!(
            Formula::parse("-x^2").unwrap_err().to_string(),
            "unknown identifier `x` at column 2 (the symbols are m2, le, j, L1, L2, d2, theta2, \
             alpha0, beta0, u{2j-1}, u{2j}, u{2j+1}, u{2j+2})"
        );
    }

    #[test]
    fn literals_and_mutants() {
        let f = Formula::parse("1/20*m2*le^2*(10*j - 7)").unwrap();
        assert_eq!(f.literals(), vec![1.0, 20.0, 2.0, 10.0, 7.0]);
        let g = f.with_literal(4, 3.0).unwrap();
        let s = at();
        assert!((g.eval(&s) - 2.0 * 0.25 * 27.0 / 20.0).abs() < 1e-15);
        assert!(f.with_literal(5, 0.0).is_none());
    }

    #[test]
    fn errors_not_panics() {
        for src in [
            "", "  ", "(", "m2*", "sin m2", "u{2j+3}", "1..2", "m2 le", "#", "1e400",
        ] {
            assert!(Formula::parse(src).is_err(), "{src:?}");
        }
        let deep = format!("{}m2{}", "(".repeat(100), ")".repeat(100));
        assert!(matches!(
            Formula::parse(&deep),
            Err(FormulaError::TooDeep { .. })
        ));
        let signs = format!("{}m2", "-".repeat(1000));
        assert!(matches!(
            Formula::parse(&signs),
            Err(FormulaError::TooDeep { .. })
        ));
    }
}
