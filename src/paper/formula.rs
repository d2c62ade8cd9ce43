//! The formula language of the `derivations/*.toml` tables: the paper's printed entries and their
//! corrected closed forms, as data that can be evaluated, listed and mutated.
//!
//! Grammar (lowest precedence first; the same shape as [`crate::expr`], other symbols):
//!
//! ```text
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          right-associative
//! primary := number | symbol | ('sin' | 'cos') '(' sum ')' | '(' sum ')'
//! symbol  := m2 | le | j | L1 | L2 | d2 | theta2 | alpha0 | beta0
//!          | u{2j-1} | u{2j} | u{2j+1} | u{2j+2}
//! ```
//!
//! There is no implicit multiplication (`m2*le`, not `m2 le`); numbers are decimal with an
//! optional exponent. Every number literal is a coefficient that [`Formula::with_literal`] can
//! change, which is how the tests show that each coefficient of a closed form is pinned down.
//!
//! # References
//! My & Bien (2020), eqs. 6, 9–15 (the symbols).

use std::collections::BTreeSet;
use std::fmt;

use crate::kinematics::Geometry;
use crate::model::Model;
use crate::scene::JointKind;

/// How deeply the parser may recurse (each parenthesis, call, sign or exponent is one level). It
/// bounds the depth of the formula tree, so evaluation and drop cannot overflow the stack.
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

/// Why a formula failed to parse. Positions are 1-based character columns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FormulaError {
    /// The source is empty or only whitespace.
    #[error("empty formula")]
    Empty,
    /// A character that is no part of the language.
    #[error("unexpected character {ch:?} at column {pos}")]
    UnexpectedChar {
        /// column of the character
        pos: usize,
        /// the character
        ch: char,
    },
    /// A number literal that does not parse.
    #[error("malformed number `{text}` at column {pos}")]
    BadNumber {
        /// column where the literal starts
        pos: usize,
        /// the literal's text
        text: String,
    },
    /// An identifier that is neither a symbol nor a function.
    #[error("unknown symbol `{name}` at column {pos}")]
    UnknownSymbol {
        /// column where the identifier starts
        pos: usize,
        /// the identifier
        name: String,
    },
    /// Something else was expected here.
    #[error("expected {what} at column {pos}")]
    Expected {
        /// column (one past the end for the end of input)
        pos: usize,
        /// what was expected
        what: &'static str,
    },
    /// Deeper than [`MAX_NESTING`].
    #[error("formula nested deeper than {MAX_NESTING} levels at column {pos}")]
    TooDeep {
        /// column where the limit was reached
        pos: usize,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Func {
    Sin,
    Cos,
}

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Num(f64),
    Sym(Symbol),
    Neg(Box<Node>),
    /// Σ ±terms (`true`: subtracted).
    Sum(Vec<(bool, Node)>),
    /// Π factors^(±1) (`true`: divided by).
    Product(Vec<(bool, Node)>),
    Pow(Box<Node>, Box<Node>),
    Call(Func, Box<Node>),
}

impl Node {
    fn eval(&self, s: &Symbols) -> f64 {
        match self {
            Node::Num(v) => *v,
            Node::Sym(k) => s.get(*k),
            Node::Neg(a) => -a.eval(s),
            Node::Sum(terms) => terms.iter().fold(0.0, |acc, (minus, t)| {
                if *minus {
                    acc - t.eval(s)
                } else {
                    acc + t.eval(s)
                }
            }),
            Node::Product(fs) => fs.iter().fold(1.0, |acc, (div, f)| {
                if *div {
                    acc / f.eval(s)
                } else {
                    acc * f.eval(s)
                }
            }),
            Node::Pow(a, b) => {
                let (x, y) = (a.eval(s), b.eval(s));
                if y.fract() == 0.0 && y.abs() <= 64.0 {
                    x.powi(y as i32)
                } else {
                    x.powf(y)
                }
            }
            Node::Call(Func::Sin, a) => a.eval(s).sin(),
            Node::Call(Func::Cos, a) => a.eval(s).cos(),
        }
    }

    /// Visits every node in a fixed (pre-)order.
    fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Node)) {
        f(self);
        match self {
            Node::Num(_) | Node::Sym(_) => {}
            Node::Neg(a) | Node::Call(_, a) => a.visit(f),
            Node::Pow(a, b) => {
                a.visit(f);
                b.visit(f);
            }
            Node::Sum(v) | Node::Product(v) => v.iter().for_each(|(_, n)| n.visit(f)),
        }
    }

    /// Replaces the `k`-th number literal (in [`Node::visit`] order), counting down `k`.
    fn replace_literal(&mut self, k: &mut usize, value: f64) -> bool {
        match self {
            Node::Num(v) => {
                if *k == 0 {
                    *v = value;
                    return true;
                }
                *k -= 1;
                false
            }
            Node::Sym(_) => false,
            Node::Neg(a) | Node::Call(_, a) => a.replace_literal(k, value),
            Node::Pow(a, b) => a.replace_literal(k, value) || b.replace_literal(k, value),
            Node::Sum(v) | Node::Product(v) => {
                v.iter_mut().any(|(_, n)| n.replace_literal(k, value))
            }
        }
    }
}

/// A parsed formula: its source text and its tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Formula {
    source: String,
    root: Node,
}

impl Formula {
    /// Parses `src` (grammar in the module docs).
    pub fn parse(src: &str) -> Result<Formula, FormulaError> {
        let chars: Vec<char> = src.chars().collect();
        let mut p = Parser {
            chars: &chars,
            pos: 0,
            depth: 0,
        };
        p.skip_ws();
        if p.pos == chars.len() {
            return Err(FormulaError::Empty);
        }
        let root = p.sum()?;
        p.skip_ws();
        if p.pos != chars.len() {
            return Err(FormulaError::Expected {
                pos: p.pos + 1,
                what: "an operator or the end of the formula",
            });
        }
        Ok(Formula {
            source: src.to_string(),
            root,
        })
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The value at `s`.
    pub fn eval(&self, s: &Symbols) -> f64 {
        self.root.eval(s)
    }

    /// The symbols the formula uses.
    pub fn symbols(&self) -> BTreeSet<Symbol> {
        let mut out = BTreeSet::new();
        self.root.visit(&mut |n| {
            if let Node::Sym(s) = n {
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

struct Parser<'a> {
    chars: &'a [char],
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.chars.get(self.pos).is_some_and(|c| c.is_whitespace()) {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos).copied()
    }

    fn enter(&mut self) -> Result<(), FormulaError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            Err(FormulaError::TooDeep { pos: self.pos + 1 })
        } else {
            Ok(())
        }
    }

    fn sum(&mut self) -> Result<Node, FormulaError> {
        let mut terms = vec![(false, self.product()?)];
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            terms.push((c == '-', self.product()?));
        }
        Ok(if terms.len() == 1 {
            terms.remove(0).1
        } else {
            Node::Sum(terms)
        })
    }

    fn product(&mut self) -> Result<Node, FormulaError> {
        let mut factors = vec![(false, self.unary()?)];
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            factors.push((c == '/', self.unary()?));
        }
        Ok(if factors.len() == 1 {
            factors.remove(0).1
        } else {
            Node::Product(factors)
        })
    }

    fn unary(&mut self) -> Result<Node, FormulaError> {
        match self.peek() {
            Some(c @ ('+' | '-')) => {
                self.pos += 1;
                self.enter()?;
                let a = self.unary()?;
                self.depth -= 1;
                Ok(if c == '-' { Node::Neg(Box::new(a)) } else { a })
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Node, FormulaError> {
        let base = self.primary()?;
        if self.peek() == Some('^') {
            self.pos += 1;
            self.enter()?;
            let exp = self.unary()?;
            self.depth -= 1;
            return Ok(Node::Pow(Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn expect(&mut self, ch: char, what: &'static str) -> Result<(), FormulaError> {
        if self.peek() == Some(ch) {
            self.pos += 1;
            Ok(())
        } else {
            Err(FormulaError::Expected {
                pos: self.pos + 1,
                what,
            })
        }
    }

    fn primary(&mut self) -> Result<Node, FormulaError> {
        let Some(c) = self.peek() else {
            return Err(FormulaError::Expected {
                pos: self.pos + 1,
                what: "a number, a symbol or '('",
            });
        };
        if c == '(' {
            self.pos += 1;
            self.enter()?;
            let inner = self.sum()?;
            self.depth -= 1;
            self.expect(')', "')'")?;
            return Ok(inner);
        }
        if c.is_ascii_digit() || c == '.' {
            return self.number();
        }
        if c.is_ascii_alphabetic() {
            return self.identifier();
        }
        Err(FormulaError::UnexpectedChar {
            pos: self.pos + 1,
            ch: c,
        })
    }

    fn number(&mut self) -> Result<Node, FormulaError> {
        let start = self.pos;
        let at = |p: &Self, i: usize| p.chars.get(i).copied();
        while at(self, self.pos).is_some_and(|c| c.is_ascii_digit() || c == '.') {
            self.pos += 1;
        }
        if at(self, self.pos).is_some_and(|c| c == 'e' || c == 'E') {
            let mut k = self.pos + 1;
            if at(self, k).is_some_and(|c| c == '+' || c == '-') {
                k += 1;
            }
            if at(self, k).is_some_and(|c| c.is_ascii_digit()) {
                self.pos = k;
                while at(self, self.pos).is_some_and(|c| c.is_ascii_digit()) {
                    self.pos += 1;
                }
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Node::Num(v)),
            _ => Err(FormulaError::BadNumber {
                pos: start + 1,
                text,
            }),
        }
    }

    fn identifier(&mut self) -> Result<Node, FormulaError> {
        let start = self.pos;
        while self
            .chars
            .get(self.pos)
            .is_some_and(|c| c.is_ascii_alphanumeric())
        {
            self.pos += 1;
        }
        // `u{…}`: the braces are part of the name.
        if self.chars.get(self.pos) == Some(&'{') {
            while self.pos < self.chars.len() && self.chars[self.pos] != '}' {
                self.pos += 1;
            }
            self.pos = (self.pos + 1).min(self.chars.len());
        }
        let name: String = self.chars[start..self.pos].iter().collect();
        let func = match name.as_str() {
            "sin" => Some(Func::Sin),
            "cos" => Some(Func::Cos),
            _ => None,
        };
        if let Some(func) = func {
            self.expect('(', "'(' after a function name")?;
            self.enter()?;
            let arg = self.sum()?;
            self.depth -= 1;
            self.expect(')', "')'")?;
            return Ok(Node::Call(func, Box::new(arg)));
        }
        Symbol::from_name(&name)
            .map(Node::Sym)
            .ok_or(FormulaError::UnknownSymbol {
                pos: start + 1,
                name,
            })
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
            "unknown symbol `x` at column 2"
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
