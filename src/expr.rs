//! A small expression language in the time variable `t`, used for desired tip paths
//! (`[trajectory] kind = "expr"`) and drives (`[drive]`) in scene files (SPEC §3), and the one
//! grammar that other formula languages of the crate share ([`crate::paper::formula`]: the
//! paper's printed mass-matrix entries, in symbols such as `m2` and `le` instead of `t`).
//!
//! Grammar (lowest precedence first):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          right-associative: 2^3^2 = 2^(3^2)
//! primary := number | variable | constant | func '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! Here the variable is `t` and the constant `pi`; another language names its own (its
//! vocabulary). `^` binds tighter than unary minus, so `-t^2` is `-(t^2)`; its exponent may
//! carry a sign (`2^-t`). Functions of one argument: `sin cos tan exp ln sqrt abs`; of two:
//! `min max`. Numbers are decimal with an optional exponent (`1e-3`, `.5`, `2.`). There is no
//! implicit multiplication: write `2*t`, not `2t`.
//!
//! Evaluation is generic over num-dual's [`DualNum`], so time derivatives are exact
//! (automatic differentiation), never finite differences. A power `x^p` with a constant
//! non-integer p > 1 at x = 0 takes the analytic limits of its derivatives where they are
//! finite (see [`Expr::eval`]); [`Expr::checked_derivatives`] turns any value or derivative that
//! is still not finite into an [`EvalError`] naming the scene key, the expression and the time.

use std::any::Any;
use std::fmt;
use std::marker::PhantomData;

use num_dual::{Dual2, Dual2_64, Dual64, DualNum};

/// How deeply the parser may recurse in an expression in `t` (each parenthesis, function call,
/// sign or exponent costs one or two levels). It bounds the parser's, the evaluator's and the
/// destructor's stack use so that no input can overflow the stack; real expressions use a
/// handful of levels.
pub const MAX_NESTING: usize = 256;

/// The function names the language knows, for error messages.
const KNOWN_FUNCTIONS: &str = "sin, cos, tan, exp, ln, sqrt, abs, min, max";

/// Why an expression failed to parse. Positions are 1-based character columns in the source.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExprError {
    /// The source is empty or only whitespace.
    #[error("empty expression")]
    Empty,
    /// A character that is no part of the language.
    #[error("unexpected character {ch:?} at column {pos}")]
    UnexpectedChar {
        /// column of the character
        pos: usize,
        /// the character
        ch: char,
    },
    /// A number literal that does not parse or is out of the range of `f64`.
    #[error("malformed number `{text}` at column {pos}")]
    BadNumber {
        /// column where the literal starts
        pos: usize,
        /// the literal's text
        text: String,
    },
    /// An identifier that is neither a variable or constant of the language nor a function.
    #[error("unknown identifier `{name}` at column {pos} ({known})")]
    UnknownIdentifier {
        /// column where the identifier starts
        pos: usize,
        /// the identifier
        name: String,
        /// what the language knows instead, e.g. "the variable is `t`, the constant `pi`"
        known: &'static str,
    },
    /// A call of a function the language does not have.
    #[error("unknown function `{name}` at column {pos} (known: {KNOWN_FUNCTIONS})")]
    UnknownFunction {
        /// column where the name starts
        pos: usize,
        /// the name
        name: String,
    },
    /// A known function called with the wrong number of arguments.
    #[error("function `{name}` at column {pos} takes {expected} argument(s), got {found}")]
    WrongArity {
        /// column where the name starts
        pos: usize,
        /// the function's name
        name: &'static str,
        /// how many arguments it takes
        expected: usize,
        /// how many it was given
        found: usize,
    },
    /// A token where the grammar expects something else (including trailing garbage and a
    /// premature end of the input).
    #[error("unexpected {found} at column {pos}, expected {expected}")]
    Unexpected {
        /// column of the token
        pos: usize,
        /// what was found, e.g. "`*`", "number `2`", "end of expression"
        found: String,
        /// what the grammar expects there
        expected: &'static str,
    },
    /// A `(` without its `)`.
    #[error("unbalanced parentheses: `(` at column {pos} is never closed")]
    UnclosedParen {
        /// column of the `(`
        pos: usize,
    },
    /// A `)` without its `(`.
    #[error("unbalanced parentheses: `)` at column {pos} has no matching `(`")]
    UnmatchedParen {
        /// column of the `)`
        pos: usize,
    },
    /// Nesting beyond the language's limit ([`MAX_NESTING`] for expressions in `t`).
    #[error("expression nested too deeply at column {pos} (limit {limit} levels)")]
    TooDeep {
        /// column where the limit was reached
        pos: usize,
        /// the limit
        limit: usize,
    },
}

/// A number for a one-line message: at most 6 significant digits (`0.1`, `-5e15`,
/// `1.23457e-300`), never the long expansion that `{}` gives some `f64`; NaN and ±inf as such.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 {
            return write!(f, "{x}");
        }
        // rounded to 6 significant digits; `{}` of the rounded value is then short
        let r: f64 = format!("{x:.5e}").parse().unwrap_or(x);
        if (1e-4..1e6).contains(&r.abs()) {
            write!(f, "{r}")
        } else {
            write!(f, "{r:e}")
        }
    }
}

/// A number for a message at full precision but bounded length: Rust's shortest round-trip
/// `{}` where that has no long run of padding zeros (1e-5 ≤ |x| < 1e16: at most 17 significant
/// digits), else the same digits in exponent form (`1.2345e-300`, not 300 digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plain(pub f64);

impl fmt::Display for Plain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// An expression whose value or one of its time derivatives is not finite at a time where it
/// is evaluated (a pole, `ln(0)`, the infinite rate of `sqrt(t)` at t = 0, ...). The message
/// names the scene key, the expression and the time, and gives what was found: the value from
/// `f64`, the first derivative from a first-order dual number and the second from `Dual2`, so
/// that each is reported as finite if it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = \"{expr}\" is not finite at t = {t} s: {found}", t = Short(*t), found = self.found())]
pub struct EvalError {
    /// The scene key, e.g. `drive.f1` or `trajectory.x`.
    pub key: &'static str,
    /// The expression's source text.
    pub expr: String,
    /// The time \[s\].
    pub t: f64,
    /// The value there.
    pub value: f64,
    /// The first time derivative there, if it was asked for.
    pub first: Option<f64>,
    /// The second time derivative there, if it was asked for.
    pub second: Option<f64>,
}

impl EvalError {
    fn found(&self) -> String {
        let mut s = format!("value {}", Short(self.value));
        if let Some(d) = self.first {
            s += &format!(", first derivative {}", Short(d));
        }
        if let Some(d) = self.second {
            s += &format!(", second derivative {}", Short(d));
        }
        s
    }
}

/// The variable and constant names of a language built on this grammar, and its limits.
/// Function names are the grammar's own and common to every language.
pub(crate) trait Vocabulary {
    /// The language's variables (the time `t`; the symbols of a formula).
    type Var: Copy + fmt::Debug + PartialEq;
    /// What an identifier that is not a function names, if anything.
    fn lookup(name: &str) -> Option<Leaf<Self::Var>>;
    /// What [`ExprError::UnknownIdentifier`] lists as known.
    const KNOWN: &'static str;
    /// What an error says the grammar expects where an operand goes.
    const OPERAND: &'static str;
    /// The nesting limit ([`ExprError::TooDeep`]).
    const MAX_NESTING: usize;
    /// Whether subtrees without variables are folded to their value at parse time (a formula
    /// keeps every number literal, so that each can be changed on its own).
    const FOLD: bool;
    /// Whether an identifier may end in a braced part, as in `u{2j-1}`.
    const BRACED: bool;
}

/// What an identifier names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Leaf<V> {
    /// A variable.
    Var(V),
    /// A named constant (`pi`).
    Const(f64),
}

/// The time `t`, the one variable of scene expressions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Time;

/// The vocabulary of scene expressions: `t` and `pi`.
struct TimeVocabulary;

impl Vocabulary for TimeVocabulary {
    type Var = Time;
    fn lookup(name: &str) -> Option<Leaf<Time>> {
        match name {
            "t" => Some(Leaf::Var(Time)),
            "pi" => Some(Leaf::Const(std::f64::consts::PI)),
            _ => None,
        }
    }
    const KNOWN: &'static str = "the variable is `t`, the constant `pi`";
    const OPERAND: &'static str = "a number, `t`, `pi`, a function or `(`";
    const MAX_NESTING: usize = MAX_NESTING;
    const FOLD: bool = true;
    const BRACED: bool = false;
}

/// A parsed expression in `t`, with the source it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    root: Node<Time>,
    source: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Func1 {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Abs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Func2 {
    Min,
    Max,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AddOp {
    Add,
    Sub,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum MulOp {
    Mul,
    Div,
}

/// The syntax tree over variables `V`. Chains of `+ -` and `* /` are n-ary so that a long sum
/// does not make a deep tree; nesting depth is bounded by the language's limit. In a language
/// that folds, subtrees without variables are folded to `Num`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Node<V> {
    Num(f64),
    Var(V),
    Neg(Box<Node<V>>),
    Sum(Box<Node<V>>, Vec<(AddOp, Node<V>)>),
    Product(Box<Node<V>>, Vec<(MulOp, Node<V>)>),
    Pow(Box<Node<V>>, Box<Node<V>>),
    Call1(Func1, Box<Node<V>>),
    Call2(Func2, Box<Node<V>>, Box<Node<V>>),
}

/// Parses `src` in the language `L`; see the [module documentation](self) for the grammar.
pub(crate) fn parse_in<L: Vocabulary>(src: &str) -> Result<Node<L::Var>, ExprError> {
    let tokens = lex(src, L::BRACED)?;
    let mut parser = Parser::<L> {
        tokens,
        at: 0,
        depth: 0,
        open_parens: 0,
        language: PhantomData,
    };
    if parser.peek().tok == Tok::End {
        return Err(ExprError::Empty);
    }
    let root = parser.expr()?;
    let next = parser.peek();
    match next.tok {
        Tok::End => Ok(root),
        Tok::Close => Err(ExprError::UnmatchedParen { pos: next.pos }),
        _ => Err(parser.unexpected("an operator or the end of the expression")),
    }
}

impl Expr {
    /// Parses `src`; see the [module documentation](self) for the grammar.
    ///
    /// # Errors
    /// [`ExprError`] naming the problem and its column: empty input, unknown identifiers or
    /// functions, wrong argument counts, unbalanced parentheses, trailing garbage.
    pub fn parse(src: &str) -> Result<Expr, ExprError> {
        Ok(Expr {
            root: parse_in::<TimeVocabulary>(src)?,
            source: src.to_string(),
        })
    }

    /// The source text the expression was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether the expression depends on `t` at all (a constant folds to a single number).
    pub fn is_constant(&self) -> bool {
        matches!(self.root, Node::Num(_))
    }

    /// Evaluates the expression at `t` (in s) in any num-dual scalar, so that derivatives with
    /// respect to `t` come out exact. Outside a function's domain (`ln` of a negative number,
    /// `sqrt(-1)`, a non-integer power of a negative base) the result is NaN, as in `f64`.
    ///
    /// A power `x^p` with a constant non-integer p > 1 at x = 0 exactly takes the analytic
    /// limits: value and first derivative 0, the second 0 for p > 2 and +inf for 1 < p < 2
    /// (`t^2.5` at t = 0 is (0, 0, 0), `t^1.5` is (0, 0, inf)), in `f64`, `Dual64` and
    /// `Dual2_64`; other scalars get `powf`.
    pub fn eval<D: DualNum<Primitive = f64> + Copy>(&self, t: D) -> D {
        self.root.eval(&|_| t)
    }

    /// Evaluates the expression at `t` (in s).
    pub fn eval_f64(&self, t: f64) -> f64 {
        self.eval(t)
    }

    /// Value, first and second time derivative at `t` (in s): `(e, de/dt, d²e/dt²)`, by
    /// num-dual's `Dual2` (exact up to rounding).
    pub fn derivatives(&self, t: f64) -> (f64, f64, f64) {
        let x = Dual2::<f64>::from_re(t).derivative();
        let y = self.eval(x);
        (y.re, y.v1, y.v2)
    }

    /// The value at `t` \[s\], or an [`EvalError`] naming `key` (the scene key the expression
    /// came from), the expression and the time if it is not finite.
    pub fn checked_value(&self, key: &'static str, t: f64) -> Result<f64, EvalError> {
        let v = self.eval_f64(t);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.eval_error(key, t, false))
        }
    }

    /// [`Expr::derivatives`], or an [`EvalError`] naming `key`, the expression and the time if
    /// the value or either derivative is not finite.
    pub fn checked_derivatives(
        &self,
        key: &'static str,
        t: f64,
    ) -> Result<(f64, f64, f64), EvalError> {
        let d = self.derivatives(t);
        if d.0.is_finite() && d.1.is_finite() && d.2.is_finite() {
            Ok(d)
        } else {
            Err(self.eval_error(key, t, true))
        }
    }

    /// The error at `t`: the value in `f64` and, with `rates`, the first derivative from
    /// `Dual64` and the second from `Dual2`, each in the lowest-order scalar that carries it
    /// (a higher-order one can turn a finite lower derivative into NaN through `inf·0`).
    fn eval_error(&self, key: &'static str, t: f64, rates: bool) -> EvalError {
        EvalError {
            key,
            expr: self.source.clone(),
            t,
            value: self.eval_f64(t),
            first: rates.then(|| self.eval(Dual64::from_re(t).derivative()).eps),
            second: rates.then(|| self.derivatives(t).2),
        }
    }
}

impl fmt::Display for Expr {
    /// Writes the source text.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

impl serde::Serialize for Expr {
    /// Serializes as the source text.
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.source)
    }
}

impl std::str::FromStr for Expr {
    type Err = ExprError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Expr::parse(s)
    }
}

/// `b^p` for a constant real, non-integer `p`.
///
/// `powf` of a dual number at `b.re() = 0` forms 0^(p−3) = inf and multiplies it by 0, so even
/// the value of `t^2.5` at t = 0 would come out NaN. For p > 1 the limits are known
/// ([`pow_at_zero`]); elsewhere, and for p < 1 (whose first derivative is infinite at 0),
/// `powf`.
fn pow_real<D: DualNum<Primitive = f64> + Copy>(b: D, p: f64) -> D {
    if b.re() == 0.0 && p > 1.0 {
        if let Some(r) = pow_at_zero(b, p) {
            return r;
        }
    }
    b.powf(p)
}

/// `b^p` at `b.re() = 0` for a non-integer p > 1 by the chain rule with the analytic
/// derivatives of x^p at 0: (x^p)′ = p·x^(p−1) = 0, and (x^p)″ = p(p−1)·x^(p−2) = 0 for p > 2,
/// +inf for 1 < p < 2. So the value and the first derivative are 0, and the second,
/// p(p−1)·b^(p−2)·ḃ² + p·b^(p−1)·b̈, is 0 for p > 2 and +inf for 1 < p < 2 where ḃ ≠ 0; where
/// ḃ = 0, b behaves as b̈·τ²/2 and b^p as τ^(2p) with 2p > 2, so it is 0 again. Done for the
/// scalars the toolkit differentiates expressions in (`f64`, `Dual64`, `Dual2_64`), whose
/// parts it reads; `None` for any other scalar (the caller falls back to `powf`).
fn pow_at_zero<D: DualNum<Primitive = f64> + Copy>(b: D, p: f64) -> Option<D> {
    let any = &b as &dyn Any;
    let out: Box<dyn Any> = if any.is::<f64>() {
        Box::new(0.0_f64)
    } else if any.is::<Dual64>() {
        Box::new(Dual64::new(0.0, 0.0))
    } else if let Some(d) = any.downcast_ref::<Dual2_64>() {
        let v2 = if p > 2.0 || d.v1 == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        Box::new(Dual2_64::new(0.0, 0.0, v2))
    } else {
        return None;
    };
    out.downcast_ref::<D>().copied()
}

impl<V: Copy> Node<V> {
    /// The value with the variables given by `var`, in any num-dual scalar.
    pub(crate) fn eval<D: DualNum<Primitive = f64> + Copy>(&self, var: &impl Fn(V) -> D) -> D {
        match self {
            Node::Num(c) => D::from(*c),
            Node::Var(v) => var(*v),
            Node::Neg(a) => -a.eval(var),
            Node::Sum(first, rest) => rest.iter().fold(first.eval(var), |acc, (op, n)| match op {
                AddOp::Add => acc + n.eval(var),
                AddOp::Sub => acc - n.eval(var),
            }),
            Node::Product(first, rest) => {
                rest.iter().fold(first.eval(var), |acc, (op, n)| match op {
                    MulOp::Mul => acc * n.eval(var),
                    MulOp::Div => acc / n.eval(var),
                })
            }
            Node::Pow(base, exponent) => {
                let b = base.eval(var);
                match exponent.constant() {
                    Some(c) if c.fract() == 0.0 && c.abs() <= f64::from(i32::MAX) => {
                        // exact integer exponent: the cast is lossless
                        b.powi(c as i32)
                    }
                    Some(c) => pow_real(b, c),
                    None => b.powd(exponent.eval(var)),
                }
            }
            Node::Call1(f, a) => {
                let x = a.eval(var);
                match f {
                    Func1::Sin => x.sin(),
                    Func1::Cos => x.cos(),
                    Func1::Tan => x.tan(),
                    Func1::Exp => x.exp(),
                    Func1::Ln => x.ln(),
                    Func1::Sqrt => x.sqrt(),
                    Func1::Abs => x.abs(),
                }
            }
            Node::Call2(f, a, b) => {
                let (x, y) = (a.eval(var), b.eval(var));
                // branch on the real part; NaN propagates
                if x.re().is_nan() {
                    return x;
                }
                if y.re().is_nan() {
                    return y;
                }
                // At a tie the two branches have the same value but may differ in their
                // derivatives: take the mean of the two (the midpoint of the subdifferential),
                // so that a piecewise path written as f(min(t, T)) + g(max(t − T, 0)) has the
                // right one-sided-mean rate at its joint.
                if x.re() == y.re() {
                    return (x + y) * 0.5;
                }
                let x_first = match f {
                    Func2::Min => x.re() < y.re(),
                    Func2::Max => x.re() > y.re(),
                };
                if x_first { x } else { y }
            }
        }
    }

    /// The value of a subtree without variables (`None` if it has one).
    fn constant(&self) -> Option<f64> {
        match self {
            Node::Num(c) => Some(*c),
            _ if self.has_var() => None,
            _ => Some(self.eval(&|_| f64::NAN)),
        }
    }

    fn has_var(&self) -> bool {
        let mut found = false;
        self.visit(&mut |n| found |= matches!(n, Node::Var(_)));
        found
    }

    /// Visits every node in pre-order, operands left to right (number literals therefore in
    /// source order).
    pub(crate) fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Node<V>)) {
        f(self);
        match self {
            Node::Num(_) | Node::Var(_) => {}
            Node::Neg(a) | Node::Call1(_, a) => a.visit(f),
            Node::Pow(a, b) | Node::Call2(_, a, b) => {
                a.visit(f);
                b.visit(f);
            }
            Node::Sum(a, rest) => {
                a.visit(f);
                rest.iter().for_each(|(_, n)| n.visit(f));
            }
            Node::Product(a, rest) => {
                a.visit(f);
                rest.iter().for_each(|(_, n)| n.visit(f));
            }
        }
    }

    /// Replaces the `k`-th number literal (in [`Node::visit`] order) by `value`, counting `k`
    /// down; whether it was found.
    pub(crate) fn replace_literal(&mut self, k: &mut usize, value: f64) -> bool {
        match self {
            Node::Num(v) => {
                if *k == 0 {
                    *v = value;
                    return true;
                }
                *k -= 1;
                false
            }
            Node::Var(_) => false,
            Node::Neg(a) | Node::Call1(_, a) => a.replace_literal(k, value),
            Node::Pow(a, b) | Node::Call2(_, a, b) => {
                a.replace_literal(k, value) || b.replace_literal(k, value)
            }
            Node::Sum(a, rest) => {
                a.replace_literal(k, value)
                    || rest.iter_mut().any(|(_, n)| n.replace_literal(k, value))
            }
            Node::Product(a, rest) => {
                a.replace_literal(k, value)
                    || rest.iter_mut().any(|(_, n)| n.replace_literal(k, value))
            }
        }
    }

    /// Replaces a node whose children are all numbers by its value.
    fn fold(self) -> Node<V> {
        let constant = match &self {
            Node::Num(_) | Node::Var(_) => return self,
            Node::Neg(a) | Node::Call1(_, a) => a.is_num(),
            Node::Sum(a, rest) => a.is_num() && rest.iter().all(|(_, n)| n.is_num()),
            Node::Product(a, rest) => a.is_num() && rest.iter().all(|(_, n)| n.is_num()),
            Node::Pow(a, b) | Node::Call2(_, a, b) => a.is_num() && b.is_num(),
        };
        if constant {
            Node::Num(self.eval(&|_| f64::NAN))
        } else {
            self
        }
    }

    fn is_num(&self) -> bool {
        matches!(self, Node::Num(_))
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Open,
    Close,
    Comma,
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    /// 1-based character column
    pos: usize,
}

/// The tokens of `src`; with `braced`, an identifier may end in `{...}` (part of its name).
fn lex(src: &str, braced: bool) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let pos = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let single = match c {
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '*' => Some(Tok::Star),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            '(' => Some(Tok::Open),
            ')' => Some(Tok::Close),
            ',' => Some(Tok::Comma),
            _ => None,
        };
        if let Some(tok) = single {
            tokens.push(Token { tok, pos });
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < chars.len() && chars[i] == '.' {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                i += 1;
                if i < chars.len() && (chars[i] == '+' || chars[i] == '-') {
                    i += 1;
                }
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            let text: String = chars[start..i].iter().collect();
            let value = parse_number(&text).ok_or(ExprError::BadNumber { pos, text })?;
            tokens.push(Token {
                tok: Tok::Num(value),
                pos,
            });
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            if braced && chars.get(i) == Some(&'{') {
                while i < chars.len() && chars[i] != '}' {
                    i += 1;
                }
                i = (i + 1).min(chars.len());
            }
            tokens.push(Token {
                tok: Tok::Ident(chars[start..i].iter().collect()),
                pos,
            });
        } else {
            return Err(ExprError::UnexpectedChar { pos, ch: c });
        }
    }
    tokens.push(Token {
        tok: Tok::End,
        pos: chars.len() + 1,
    });
    Ok(tokens)
}

/// A finite number literal with at least one digit in its mantissa and, if it has an exponent
/// marker, at least one exponent digit.
fn parse_number(text: &str) -> Option<f64> {
    let mantissa = text.split(['e', 'E']).next().unwrap_or("");
    if !mantissa.bytes().any(|b| b.is_ascii_digit()) {
        return None;
    }
    if text.ends_with(['e', 'E', '+', '-']) {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

struct Parser<L: Vocabulary> {
    tokens: Vec<Token>,
    at: usize,
    /// current recursion depth, bounded by the language's nesting limit
    depth: usize,
    /// `(` consumed and not yet closed
    open_parens: usize,
    language: PhantomData<L>,
}

impl<L: Vocabulary> Parser<L> {
    fn peek(&self) -> &Token {
        // the token list always ends with `End`, and `at` never moves past it
        &self.tokens[self.at.min(self.tokens.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if t.tok != Tok::End {
            self.at += 1;
        }
        t
    }

    fn unexpected(&self, expected: &'static str) -> ExprError {
        let t = self.peek();
        let found = match &t.tok {
            Tok::Num(v) => format!("number `{v}`"),
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Plus => "`+`".into(),
            Tok::Minus => "`-`".into(),
            Tok::Star => "`*`".into(),
            Tok::Slash => "`/`".into(),
            Tok::Caret => "`^`".into(),
            Tok::Open => "`(`".into(),
            Tok::Close => "`)`".into(),
            Tok::Comma => "`,`".into(),
            Tok::End => "end of expression".into(),
        };
        ExprError::Unexpected {
            pos: t.pos,
            found,
            expected,
        }
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > L::MAX_NESTING {
            Err(ExprError::TooDeep {
                pos: self.peek().pos,
                limit: L::MAX_NESTING,
            })
        } else {
            Ok(())
        }
    }

    fn fold(node: Node<L::Var>) -> Node<L::Var> {
        if L::FOLD { node.fold() } else { node }
    }

    fn expr(&mut self) -> Result<Node<L::Var>, ExprError> {
        self.enter()?;
        let first = self.term()?;
        let mut rest = Vec::new();
        loop {
            let op = match self.peek().tok {
                Tok::Plus => AddOp::Add,
                Tok::Minus => AddOp::Sub,
                _ => break,
            };
            self.bump();
            rest.push((op, self.term()?));
        }
        self.depth -= 1;
        Ok(if rest.is_empty() {
            first
        } else {
            Self::fold(Node::Sum(Box::new(first), rest))
        })
    }

    fn term(&mut self) -> Result<Node<L::Var>, ExprError> {
        let first = self.unary()?;
        let mut rest = Vec::new();
        loop {
            let op = match self.peek().tok {
                Tok::Star => MulOp::Mul,
                Tok::Slash => MulOp::Div,
                _ => break,
            };
            self.bump();
            rest.push((op, self.unary()?));
        }
        Ok(if rest.is_empty() {
            first
        } else {
            Self::fold(Node::Product(Box::new(first), rest))
        })
    }

    fn unary(&mut self) -> Result<Node<L::Var>, ExprError> {
        self.enter()?;
        let node = match self.peek().tok {
            Tok::Minus => {
                self.bump();
                Self::fold(Node::Neg(Box::new(self.unary()?)))
            }
            Tok::Plus => {
                self.bump();
                self.unary()?
            }
            _ => self.power()?,
        };
        self.depth -= 1;
        Ok(node)
    }

    fn power(&mut self) -> Result<Node<L::Var>, ExprError> {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            self.bump();
            let exponent = self.unary()?;
            Ok(Self::fold(Node::Pow(Box::new(base), Box::new(exponent))))
        } else {
            Ok(base)
        }
    }

    fn primary(&mut self) -> Result<Node<L::Var>, ExprError> {
        let token = self.peek().clone();
        match token.tok {
            Tok::Num(v) => {
                self.bump();
                Ok(Node::Num(v))
            }
            Tok::Open => {
                self.bump();
                self.open_parens += 1;
                let inner = self.expr()?;
                self.close(token.pos)?;
                Ok(inner)
            }
            Tok::Ident(name) => {
                self.bump();
                self.identifier(&name, token.pos)
            }
            Tok::Close if self.open_parens == 0 => {
                Err(ExprError::UnmatchedParen { pos: token.pos })
            }
            _ => Err(self.unexpected(L::OPERAND)),
        }
    }

    /// Consumes the `)` matching the `(` at column `open`.
    fn close(&mut self, open: usize) -> Result<(), ExprError> {
        match self.peek().tok {
            Tok::Close => {
                self.bump();
                self.open_parens -= 1;
                Ok(())
            }
            Tok::End => Err(ExprError::UnclosedParen { pos: open }),
            _ => Err(self.unexpected("`)`")),
        }
    }

    fn identifier(&mut self, name: &str, pos: usize) -> Result<Node<L::Var>, ExprError> {
        enum Known {
            One(Func1, &'static str),
            Two(Func2, &'static str),
        }
        let known = match name {
            "sin" => Known::One(Func1::Sin, "sin"),
            "cos" => Known::One(Func1::Cos, "cos"),
            "tan" => Known::One(Func1::Tan, "tan"),
            "exp" => Known::One(Func1::Exp, "exp"),
            "ln" => Known::One(Func1::Ln, "ln"),
            "sqrt" => Known::One(Func1::Sqrt, "sqrt"),
            "abs" => Known::One(Func1::Abs, "abs"),
            "min" => Known::Two(Func2::Min, "min"),
            "max" => Known::Two(Func2::Max, "max"),
            _ => {
                return match L::lookup(name) {
                    Some(Leaf::Var(v)) => Ok(Node::Var(v)),
                    Some(Leaf::Const(c)) => Ok(Node::Num(c)),
                    None if self.peek().tok == Tok::Open => Err(ExprError::UnknownFunction {
                        pos,
                        name: name.to_string(),
                    }),
                    None => Err(ExprError::UnknownIdentifier {
                        pos,
                        name: name.to_string(),
                        known: L::KNOWN,
                    }),
                };
            }
        };
        if self.peek().tok != Tok::Open {
            return Err(self.unexpected("`(` after a function name"));
        }
        let open = self.bump().pos;
        self.open_parens += 1;
        self.enter()?;
        let mut args = vec![self.expr()?];
        while self.peek().tok == Tok::Comma {
            self.bump();
            args.push(self.expr()?);
        }
        self.close(open)?;
        self.depth -= 1;
        let found = args.len();
        let mut args = args.into_iter();
        let node = match (known, args.next(), args.next(), found) {
            (Known::One(f, _), Some(a), None, 1) => Node::Call1(f, Box::new(a)),
            (Known::Two(f, _), Some(a), Some(b), 2) => Node::Call2(f, Box::new(a), Box::new(b)),
            (Known::One(_, name), ..) => {
                return Err(ExprError::WrongArity {
                    pos,
                    name,
                    expected: 1,
                    found,
                });
            }
            (Known::Two(_, name), ..) => {
                return Err(ExprError::WrongArity {
                    pos,
                    name,
                    expected: 2,
                    found,
                });
            }
        };
        Ok(Self::fold(node))
    }
}
