//! Joint-force inputs of a forward run: expressions in t, or a table read from CSV.
//!
//! A table's row i gives the force held over (t_{i−1}, t_i] (zero-order hold, as `inverse`
//! writes it; row 0 holds at t_0 and before), or, with linear interpolation, the value at t_i.
//! After the last row the last value holds.

use crate::expr::{EvalError, Expr};
use crate::trajectory::FORCE_KEYS;
use std::path::Path;

/// Errors reading a force table, naming the file and the line.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ForcesError {
    /// The file cannot be read.
    #[error("{file}: {message}")]
    Io {
        /// File.
        file: String,
        /// Message.
        message: String,
    },
    /// The header lacks a column.
    #[error("{file}: line 1: header has no column `{column}` (needs t,f1,f2)")]
    MissingColumn {
        /// File.
        file: String,
        /// Column.
        column: &'static str,
    },
    /// A value is not a finite number.
    #[error("{file}: line {line}: column `{column}`: `{text}` is not a finite number")]
    BadNumber {
        /// File.
        file: String,
        /// 1-based line.
        line: usize,
        /// Column.
        column: String,
        /// The text.
        text: String,
    },
    /// Times do not increase.
    #[error("{file}: line {line}: t = {t} does not increase", t = crate::expr::Short(*t))]
    NotIncreasing {
        /// File.
        file: String,
        /// 1-based line.
        line: usize,
        /// The time.
        t: f64,
    },
    /// No data rows.
    #[error("{file}: no data rows")]
    Empty {
        /// File.
        file: String,
    },
}

/// Where the joint forces of a forward run come from.
#[derive(Clone, Debug)]
pub enum ForceInput {
    /// No joint forces.
    Zero,
    /// f1(t), f2(t) as expressions.
    Expr([Expr; 2]),
    /// A table of (t, f1, f2).
    Table {
        /// Times \[s\], increasing.
        t: Vec<f64>,
        /// Forces \[N or N·m\].
        f: Vec<[f64; 2]>,
        /// Linear interpolation instead of the zero-order hold.
        linear: bool,
    },
}

impl ForceInput {
    /// Reads columns `t,f1,f2` (more columns allowed, in any order) from a CSV file with the
    /// `csv` crate; every error names the file and, for a row, its line and column.
    pub fn from_csv(path: &Path, linear: bool) -> Result<ForceInput, ForcesError> {
        let file = path.display().to_string();
        let io = |message: String| ForcesError::Io {
            file: file.clone(),
            message,
        };
        let text = std::fs::read(path).map_err(|e| io(e.to_string()))?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_slice());
        let header = reader.headers().map_err(|e| io(e.to_string()))?.clone();
        let col = |name: &'static str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or(ForcesError::MissingColumn {
                    file: file.clone(),
                    column: name,
                })
        };
        let (ct, c1, c2) = (col("t")?, col("f1")?, col("f2")?);
        let (mut t, mut f) = (vec![], vec![]);
        for record in reader.records() {
            let record = record.map_err(|e| io(e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line() as usize);
            if record.iter().all(str::is_empty) {
                continue;
            }
            let num = |c: usize| -> Result<f64, ForcesError> {
                let text = record.get(c).unwrap_or("");
                text.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| ForcesError::BadNumber {
                        file: file.clone(),
                        line,
                        column: header[c].to_string(),
                        text: text.to_string(),
                    })
            };
            let (ti, a, b) = (num(ct)?, num(c1)?, num(c2)?);
            if t.last().is_some_and(|&last| ti <= last) {
                return Err(ForcesError::NotIncreasing { file, line, t: ti });
            }
            t.push(ti);
            f.push([a, b]);
        }
        if t.is_empty() {
            return Err(ForcesError::Empty { file });
        }
        Ok(ForceInput::Table { t, f, linear })
    }

    /// The force at time `t` \[s\], or for expressions an [`EvalError`] naming the key
    /// (`drive.f1`, `drive.f2`), the expression and the time where one is not finite (a table's
    /// values are finite by construction).
    pub fn checked_at(&self, t: f64) -> Result<[f64; 2], EvalError> {
        match self {
            ForceInput::Expr(e) => Ok([
                e[0].checked_value(FORCE_KEYS[0], t)?,
                e[1].checked_value(FORCE_KEYS[1], t)?,
            ]),
            _ => Ok(self.at(t)),
        }
    }

    /// The force at time `t` \[s\].
    pub fn at(&self, t: f64) -> [f64; 2] {
        match self {
            ForceInput::Zero => [0.0, 0.0],
            ForceInput::Expr(e) => [e[0].eval_f64(t), e[1].eval_f64(t)],
            ForceInput::Table { t: ts, f, linear } => {
                // Rows within a relative 1e-9 of t count as at t (grid times written as text).
                let slack = 1e-9 * ts.last().map_or(1.0, |x| x.abs().max(1.0));
                let k = ts.partition_point(|&ti| ti < t - slack);
                if k >= ts.len() {
                    return f[ts.len() - 1];
                }
                if !linear || k == 0 || (ts[k] - t).abs() <= slack {
                    return f[k];
                }
                let w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
                [
                    f[k - 1][0] + w * (f[k][0] - f[k - 1][0]),
                    f[k - 1][1] + w * (f[k][1] - f[k - 1][1]),
                ]
            }
        }
    }

    /// The mean force over the step (ta, tb]: exact for the zero-order hold, the trapezoid
    /// rule otherwise. Its dot product with the joint displacement is the step's work.
    pub fn step_mean(&self, ta: f64, tb: f64) -> [f64; 2] {
        match self {
            ForceInput::Table { linear: false, .. } => self.at(tb),
            _ => {
                let (a, b) = (self.at(ta), self.at(tb));
                [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
            }
        }
    }
}
