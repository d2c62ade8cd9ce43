//! A small expression language in the time variable `t`, used for desired tip paths
//! (`[trajectory] kind = "expr"`) and drives (`[drive]`) in scene files (SPEC §3).
//!
//! Grammar (lowest precedence first):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          right-associative: 2^3^2 = 2^(3^2)
//! primary := number | 't' | 'pi' | func '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! `^` binds tighter than unary minus, so `-t^2` is `-(t^2)`; its exponent may carry a sign
//! (`2^-t`). Functions of one argument: `sin cos tan exp ln sqrt abs`; of two: `min max`.
//! Numbers are decimal with an optional exponent (`1e-3`, `.5`, `2.`). There is no implicit
//! multiplication: write `2*t`, not `2t`.
//!
//! Evaluation is generic over num-dual's [`DualNum`], so time derivatives are exact
//! (automatic differentiation), never finite differences.

use std::fmt;

use num_dual::{Dual2, DualNum};

/// How deeply the parser may recurse (each parenthesis, function call, sign or exponent costs
/// one or two levels). It bounds the parser's, the evaluator's and the destructor's stack use so
/// that no input can overflow the stack; real expressions use a handful of levels.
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
    /// An identifier that is neither `t`, `pi` nor a function.
    #[error("unknown identifier `{name}` at column {pos} (the variable is `t`, the constant `pi`)")]
    UnknownIdentifier {
        /// column where the identifier starts
        pos: usize,
        /// the identifier
        name: String,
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
    /// Nesting beyond [`MAX_NESTING`].
    #[error("expression nested too deeply at column {pos} (limit {limit} levels)")]
    TooDeep {
        /// column where the limit was reached
        pos: usize,
        /// the limit, [`MAX_NESTING`]
        limit: usize,
    },
}

/// A parsed expression in `t`, with the source it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    root: Node,
    source: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Func1 {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Abs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Func2 {
    Min,
    Max,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AddOp {
    Add,
    Sub,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MulOp {
    Mul,
    Div,
}

/// The syntax tree. Chains of `+ -` and `* /` are n-ary so that a long sum does not make a deep
/// tree; nesting depth is bounded by [`MAX_NESTING`]. Subtrees without `t` are folded to `Num`.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    Num(f64),
    T,
    Neg(Box<Node>),
    Sum(Box<Node>, Vec<(AddOp, Node)>),
    Product(Box<Node>, Vec<(MulOp, Node)>),
    Pow(Box<Node>, Box<Node>),
    Call1(Func1, Box<Node>),
    Call2(Func2, Box<Node>, Box<Node>),
}

impl Expr {
    /// Parses `src`; see the [module documentation](self) for the grammar.
    ///
    /// # Errors
    /// [`ExprError`] naming the problem and its column: empty input, unknown identifiers or
    /// functions, wrong argument counts, unbalanced parentheses, trailing garbage.
    pub fn parse(src: &str) -> Result<Expr, ExprError> {
        let tokens = lex(src)?;
        let mut parser = Parser {
            tokens,
            at: 0,
            depth: 0,
            open_parens: 0,
        };
        if parser.peek().tok == Tok::End {
            return Err(ExprError::Empty);
        }
        let root = parser.expr()?;
        let next = parser.peek();
        match next.tok {
            Tok::End => Ok(Expr {
                root,
                source: src.to_string(),
            }),
            Tok::Close => Err(ExprError::UnmatchedParen { pos: next.pos }),
            _ => Err(parser.unexpected("an operator or the end of the expression")),
        }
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
    pub fn eval<D: DualNum<Primitive = f64> + Copy>(&self, t: D) -> D {
        eval_node(&self.root, t)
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

fn eval_node<D: DualNum<Primitive = f64> + Copy>(node: &Node, t: D) -> D {
    match node {
        Node::Num(c) => D::from(*c),
        Node::T => t,
        Node::Neg(a) => -eval_node(a, t),
        Node::Sum(first, rest) => rest
            .iter()
            .fold(eval_node(first, t), |acc, (op, n)| match op {
                AddOp::Add => acc + eval_node(n, t),
                AddOp::Sub => acc - eval_node(n, t),
            }),
        Node::Product(first, rest) => {
            rest.iter()
                .fold(eval_node(first, t), |acc, (op, n)| match op {
                    MulOp::Mul => acc * eval_node(n, t),
                    MulOp::Div => acc / eval_node(n, t),
                })
        }
        Node::Pow(base, exponent) => {
            let b = eval_node(base, t);
            match **exponent {
                Node::Num(c) if c.fract() == 0.0 && c.abs() <= f64::from(i32::MAX) => {
                    // exact integer exponent: the cast is lossless
                    b.powi(c as i32)
                }
                Node::Num(c) => b.powf(c),
                ref e => b.powd(eval_node(e, t)),
            }
        }
        Node::Call1(f, a) => {
            let x = eval_node(a, t);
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
            let (x, y) = (eval_node(a, t), eval_node(b, t));
            // branch on the real part; NaN propagates
            if x.re().is_nan() {
                return x;
            }
            if y.re().is_nan() {
                return y;
            }
            // At a tie the two branches have the same value but may differ in their
            // derivatives: take the mean of the two (the midpoint of the subdifferential), so
            // that a piecewise path written as f(min(t, T)) + g(max(t − T, 0)) has the right
            // one-sided-mean rate at its joint.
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

/// Replaces a node whose children are all numbers by its value.
fn fold(node: Node) -> Node {
    let constant = match &node {
        Node::Num(_) | Node::T => return node,
        Node::Neg(a) | Node::Call1(_, a) => is_num(a),
        Node::Sum(a, rest) => is_num(a) && rest.iter().all(|(_, n)| is_num(n)),
        Node::Product(a, rest) => is_num(a) && rest.iter().all(|(_, n)| is_num(n)),
        Node::Pow(a, b) | Node::Call2(_, a, b) => is_num(a) && is_num(b),
    };
    if constant {
        Node::Num(eval_node(&node, 0.0_f64))
    } else {
        node
    }
}

fn is_num(n: &Node) -> bool {
    matches!(n, Node::Num(_))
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

fn lex(src: &str) -> Result<Vec<Token>, ExprError> {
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

struct Parser {
    tokens: Vec<Token>,
    at: usize,
    /// current recursion depth, bounded by [`MAX_NESTING`]
    depth: usize,
    /// `(` consumed and not yet closed
    open_parens: usize,
}

impl Parser {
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
        if self.depth > MAX_NESTING {
            Err(ExprError::TooDeep {
                pos: self.peek().pos,
                limit: MAX_NESTING,
            })
        } else {
            Ok(())
        }
    }

    fn expr(&mut self) -> Result<Node, ExprError> {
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
            fold(Node::Sum(Box::new(first), rest))
        })
    }

    fn term(&mut self) -> Result<Node, ExprError> {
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
            fold(Node::Product(Box::new(first), rest))
        })
    }

    fn unary(&mut self) -> Result<Node, ExprError> {
        self.enter()?;
        let node = match self.peek().tok {
            Tok::Minus => {
                self.bump();
                fold(Node::Neg(Box::new(self.unary()?)))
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

    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            self.bump();
            let exponent = self.unary()?;
            Ok(fold(Node::Pow(Box::new(base), Box::new(exponent))))
        } else {
            Ok(base)
        }
    }

    fn primary(&mut self) -> Result<Node, ExprError> {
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
            _ => Err(self.unexpected("a number, `t`, `pi`, a function or `(`")),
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

    fn identifier(&mut self, name: &str, pos: usize) -> Result<Node, ExprError> {
        enum Known {
            One(Func1, &'static str),
            Two(Func2, &'static str),
        }
        let known = match name {
            "t" => return Ok(Node::T),
            "pi" => return Ok(Node::Num(std::f64::consts::PI)),
            "sin" => Known::One(Func1::Sin, "sin"),
            "cos" => Known::One(Func1::Cos, "cos"),
            "tan" => Known::One(Func1::Tan, "tan"),
            "exp" => Known::One(Func1::Exp, "exp"),
            "ln" => Known::One(Func1::Ln, "ln"),
            "sqrt" => Known::One(Func1::Sqrt, "sqrt"),
            "abs" => Known::One(Func1::Abs, "abs"),
            "min" => Known::Two(Func2::Min, "min"),
            "max" => Known::Two(Func2::Max, "max"),
            _ if self.peek().tok == Tok::Open => {
                return Err(ExprError::UnknownFunction {
                    pos,
                    name: name.to_string(),
                });
            }
            _ => {
                return Err(ExprError::UnknownIdentifier {
                    pos,
                    name: name.to_string(),
                });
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
        Ok(fold(node))
    }
}
