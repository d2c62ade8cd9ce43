//! Walks a parsed TOML table section by section, keeping the dotted key of every value so that
//! each error can name it, and converts values to the types scenes use.

use toml::{Table, Value};

use super::error::SceneError;
use crate::expr::Expr;
use crate::robot::Configuration;

type Result<T> = std::result::Result<T, SceneError>;

/// The range a real number must lie in. Every bound also requires the number to be finite.
#[derive(Clone, Copy, Debug)]
pub(super) enum Bound {
    /// any finite number
    Finite,
    /// > 0
    Positive,
    /// ≥ 0
    NonNegative,
    /// in [0, 1]
    UnitInterval,
}

impl Bound {
    fn holds(self, v: f64) -> bool {
        match self {
            Bound::Finite => v.is_finite(),
            Bound::Positive => v > 0.0,
            Bound::NonNegative => v >= 0.0,
            Bound::UnitInterval => (0.0..=1.0).contains(&v),
        }
    }

    fn requirement(self) -> &'static str {
        match self {
            Bound::Finite => "must be finite",
            Bound::Positive => "must be > 0",
            Bound::NonNegative => "must be >= 0",
            Bound::UnitInterval => "must be in [0, 1]",
        }
    }
}

/// The largest count any scene key takes; larger values are refused as not sane.
const SANE: &str = "(larger than is sane)";

/// One table of the scene (the root or a section) with its dotted path.
pub(super) struct Section<'a> {
    file: &'a str,
    path: String,
    table: &'a Table,
}

/// The text of a scene file's `bytes`, or [`SceneError::InvalidUtf8`] naming `file`, the line,
/// the column and the byte offset of the first byte that is not UTF-8.
pub(super) fn decode(bytes: Vec<u8>, file: &str) -> Result<String> {
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let offset = e.utf8_error().valid_up_to();
        // everything before `offset` is valid UTF-8
        let before = std::str::from_utf8(&bytes[..offset]).unwrap_or("");
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        SceneError::InvalidUtf8 {
            file: printable(file),
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
            offset,
            byte: bytes[offset],
        }
    })
}

/// `file` made safe for a one-line message (control characters escaped).
pub(super) fn printable(file: &str) -> String {
    if file.chars().any(char::is_control) {
        format!("{file:?}")
    } else {
        file.to_string()
    }
}

/// A key segment as TOML would write it: bare if it can be, else quoted with escapes, so a
/// message never breaks its line.
fn segment(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}

/// What a TOML value is, for "found ..." in messages; short and on one line.
fn describe(value: &Value) -> String {
    match value {
        Value::String(s) => {
            const MAX: usize = 32;
            if s.chars().count() > MAX {
                let head: String = s.chars().take(MAX).collect();
                format!("a string ({head:?}...)")
            } else {
                format!("a string ({s:?})")
            }
        }
        Value::Integer(i) => format!("an integer ({i})"),
        Value::Float(f) => format!("a float ({f})"),
        Value::Boolean(b) => format!("a boolean ({b})"),
        Value::Datetime(_) => "a datetime".to_string(),
        Value::Array(a) => format!("an array of {} values", a.len()),
        Value::Table(_) => "a table".to_string(),
    }
}

impl<'a> Section<'a> {
    /// The root table of the file `file` (already [`printable`]).
    pub(super) fn root(file: &'a str, table: &'a Table) -> Section<'a> {
        Section {
            file,
            path: String::new(),
            table,
        }
    }

    /// The file name for messages.
    pub(super) fn file(&self) -> String {
        self.file.to_string()
    }

    /// The full dotted key of `key` in this section.
    pub(super) fn key(&self, key: &str) -> String {
        if self.path.is_empty() {
            segment(key)
        } else {
            format!("{}.{}", self.path, segment(key))
        }
    }

    /// The section's own dotted path (empty for the root).
    pub(super) fn path(&self) -> &str {
        &self.path
    }

    /// Whether the section has `key`.
    pub(super) fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    /// The section's keys that are in `keys`, in the order of `keys`.
    pub(super) fn present(&self, keys: &[&'static str]) -> Vec<&'static str> {
        keys.iter().copied().filter(|k| self.has(k)).collect()
    }

    /// Refuses any key not in `allowed` (the first one, in the table's order).
    pub(super) fn allow(&self, allowed: &[&'static str]) -> Result<()> {
        match self.table.keys().find(|k| !allowed.contains(&k.as_str())) {
            Some(k) => Err(SceneError::UnknownKey {
                file: self.file(),
                key: self.key(k),
                allowed: allowed.to_vec(),
            }),
            None => Ok(()),
        }
    }

    pub(super) fn missing(&self, key: &str) -> SceneError {
        SceneError::MissingKey {
            file: self.file(),
            key: self.key(key),
        }
    }

    pub(super) fn not_used(&self, key: &str, configuration: Configuration) -> SceneError {
        SceneError::NotUsed {
            file: self.file(),
            key: self.key(key),
            configuration,
        }
    }

    pub(super) fn bad_value(&self, key: &str, message: String) -> SceneError {
        SceneError::BadValue {
            file: self.file(),
            key: self.key(key),
            message,
        }
    }

    fn wrong_type(&self, key: String, expected: &'static str, value: &Value) -> SceneError {
        SceneError::WrongType {
            file: self.file(),
            key,
            expected,
            found: describe(value),
        }
    }

    pub(super) fn non_physical(&self, key: String, requirement: String, value: f64) -> SceneError {
        SceneError::NonPhysical {
            file: self.file(),
            key,
            requirement,
            value,
        }
    }

    /// `value` if present, else the missing-key error for `key`.
    pub(super) fn required<T>(&self, key: &str, value: Option<T>) -> Result<T> {
        value.ok_or_else(|| self.missing(key))
    }

    /// The sub-table `key`, if present.
    pub(super) fn section(&self, key: &str) -> Result<Option<Section<'a>>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(table)) => Ok(Some(Section {
                file: self.file,
                path: self.key(key),
                table,
            })),
            Some(v) => Err(self.wrong_type(self.key(key), "a table (section)", v)),
        }
    }

    /// Checks a real number against `bound`; `key` is the full key for the message.
    fn check_real(&self, key: String, v: f64, bound: Bound) -> Result<f64> {
        if !v.is_finite() {
            Err(self.non_physical(key, "must be finite".to_string(), v))
        } else if !bound.holds(v) {
            Err(self.non_physical(key, bound.requirement().to_string(), v))
        } else {
            Ok(v)
        }
    }

    /// A TOML float or integer as `f64`, or `None` for any other type.
    fn as_real(value: &Value) -> Option<f64> {
        match value {
            Value::Float(f) => Some(*f),
            // i64 to f64 rounds beyond 2^53, harmless for any physical quantity
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// The real number `key` (a TOML float or integer) within `bound`, if present.
    pub(super) fn real(&self, key: &str, bound: Bound) -> Result<Option<f64>> {
        let Some(value) = self.table.get(key) else {
            return Ok(None);
        };
        let v = Self::as_real(value)
            .ok_or_else(|| self.wrong_type(self.key(key), "a number", value))?;
        self.check_real(self.key(key), v, bound).map(Some)
    }

    /// The required real number `key` within `bound`.
    pub(super) fn real_req(&self, key: &str, bound: Bound) -> Result<f64> {
        let v = self.real(key, bound)?;
        self.required(key, v)
    }

    /// The count `key` (a TOML integer) in `min..=max`, if present.
    pub(super) fn count(&self, key: &str, min: usize, max: usize) -> Result<Option<usize>> {
        let Some(value) = self.table.get(key) else {
            return Ok(None);
        };
        let Value::Integer(i) = value else {
            return Err(self.wrong_type(self.key(key), "an integer", value));
        };
        // integers print exactly as f64 up to 2^53; the message only needs the magnitude
        let shown = *i as f64;
        match usize::try_from(*i) {
            Ok(n) if n < min => {
                Err(self.non_physical(self.key(key), format!("must be >= {min}"), shown))
            }
            Ok(n) if n > max => {
                Err(self.non_physical(self.key(key), format!("must be <= {max} {SANE}"), shown))
            }
            Ok(n) => Ok(Some(n)),
            Err(_) => Err(self.non_physical(self.key(key), format!("must be >= {min}"), shown)),
        }
    }

    /// The required count `key` in `min..=max`.
    pub(super) fn count_req(&self, key: &str, min: usize, max: usize) -> Result<usize> {
        let v = self.count(key, min, max)?;
        self.required(key, v)
    }

    /// The boolean `key`, if present.
    pub(super) fn flag(&self, key: &str) -> Result<Option<bool>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.wrong_type(self.key(key), "a boolean (true or false)", v)),
        }
    }

    /// The string `key`, if present.
    pub(super) fn text(&self, key: &str) -> Result<Option<&'a str>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.wrong_type(self.key(key), "a string", v)),
        }
    }

    /// The string `key`, which must be one of `allowed`, if present.
    pub(super) fn choice(
        &self,
        key: &str,
        what: &str,
        allowed: &[&'static str],
    ) -> Result<Option<&'static str>> {
        let Some(s) = self.text(key)? else {
            return Ok(None);
        };
        match allowed.iter().find(|a| **a == s) {
            Some(a) => Ok(Some(a)),
            None => Err(self.bad_value(
                key,
                format!("unknown {what} {s:?}; allowed: {}", allowed.join(", ")),
            )),
        }
    }

    /// The pair `key` (an array of two numbers), each within `bound`, if present.
    pub(super) fn pair(&self, key: &str, bound: Bound) -> Result<Option<[f64; 2]>> {
        const EXPECTED: &str = "an array of 2 numbers";
        let Some(value) = self.table.get(key) else {
            return Ok(None);
        };
        let Value::Array(items) = value else {
            return Err(self.wrong_type(self.key(key), EXPECTED, value));
        };
        if items.len() != 2 {
            return Err(self.wrong_type(self.key(key), EXPECTED, value));
        }
        let mut out = [0.0; 2];
        for (i, (item, slot)) in items.iter().zip(out.iter_mut()).enumerate() {
            let item_key = format!("{}[{i}]", self.key(key));
            let v = Self::as_real(item)
                .ok_or_else(|| self.wrong_type(item_key.clone(), "a number", item))?;
            *slot = self.check_real(item_key, v, bound)?;
        }
        Ok(Some(out))
    }

    /// The required pair `key`.
    pub(super) fn pair_req(&self, key: &str, bound: Bound) -> Result<[f64; 2]> {
        let v = self.pair(key, bound)?;
        self.required(key, v)
    }

    /// The expression `key` (a string in t, or a plain number for a constant), if present.
    pub(super) fn expr(&self, key: &str) -> Result<Option<Expr>> {
        let Some(value) = self.table.get(key) else {
            return Ok(None);
        };
        let src = match value {
            Value::String(s) => s.clone(),
            Value::Integer(_) | Value::Float(_) => {
                let v = self.real(key, Bound::Finite)?.unwrap_or(0.0);
                format!("{v}")
            }
            v => {
                return Err(self.wrong_type(
                    self.key(key),
                    "an expression in t (a string) or a number",
                    v,
                ));
            }
        };
        Expr::parse(&src)
            .map(Some)
            .map_err(|error| SceneError::BadExpression {
                file: self.file(),
                key: self.key(key),
                error,
            })
    }

    /// The required expression `key`.
    pub(super) fn expr_req(&self, key: &str) -> Result<Expr> {
        let v = self.expr(key)?;
        self.required(key, v)
    }
}
