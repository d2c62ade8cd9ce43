//! The CSV tables of the commands (SPEC §4), one serde record type each, read and written by
//! the `csv` crate. The field names are the columns, in the SPEC's order; floats are written
//! as the shortest text that reads back to the same `f64` (the `csv` crate's `ryu`).
//!
//! [`to_csv`] refuses a table with a NaN or an infinity (SPEC §4: no command exits 0 with one
//! in its output), naming the column and the row's time.

use serde::{Deserialize, Serialize};

/// Why a table cannot be written or read.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TableError {
    /// A value is NaN or infinite.
    #[error("column `{column}` is NaN or infinite at t = {t} s: the run's output is not finite", t = crate::expr::Short(*t))]
    NonFinite {
        /// The column.
        column: String,
        /// The row's time \[s\].
        t: f64,
    },
    /// The `csv` crate failed (writing to memory, or a malformed file).
    #[error("{0}")]
    Csv(String),
}

/// `flexlink rigid`: `t,q1,q2,q1d,q2d,q1dd,q2dd,f1,f2`, the rigid inverse kinematics and
/// dynamics at t_i \[s; m or rad, /s, /s²; N or N·m\].
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RigidRecord {
    pub t: f64,
    pub q1: f64,
    pub q2: f64,
    pub q1d: f64,
    pub q2d: f64,
    pub q1dd: f64,
    pub q2dd: f64,
    pub f1: f64,
    pub f2: f64,
}

impl From<&crate::rigid::RigidRow> for RigidRecord {
    fn from(r: &crate::rigid::RigidRow) -> RigidRecord {
        let s = &r.state;
        RigidRecord {
            t: r.t,
            q1: s.q[0],
            q2: s.q[1],
            q1d: s.qd[0],
            q2d: s.qd[1],
            q1dd: s.qdd[0],
            q2dd: s.qdd[1],
            f1: r.f[0],
            f2: r.f[1],
        }
    }
}

/// `flexlink simulate`: `t,q1,q2,q1d,q2d,f1,f2,tip_x,tip_y,w_tip,slope_tip,energy` — joints,
/// held forces, the tip χ \[m\], its deflection u_{2n+1} \[m\] and slope u_{2n+2} \[rad\], and
/// E = T + P \[J\] at t_i.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SimulateRecord {
    pub t: f64,
    pub q1: f64,
    pub q2: f64,
    pub q1d: f64,
    pub q2d: f64,
    pub f1: f64,
    pub f2: f64,
    pub tip_x: f64,
    pub tip_y: f64,
    pub w_tip: f64,
    pub slope_tip: f64,
    pub energy: f64,
}

impl From<&crate::simulate::Row> for SimulateRecord {
    fn from(r: &crate::simulate::Row) -> SimulateRecord {
        SimulateRecord {
            t: r.t,
            q1: r.q[0],
            q2: r.q[1],
            q1d: r.qd[0],
            q2d: r.qd[1],
            f1: r.f[0],
            f2: r.f[1],
            tip_x: r.tip[0],
            tip_y: r.tip[1],
            w_tip: r.w_tip,
            slope_tip: r.slope_tip,
            energy: r.energy,
        }
    }
}

/// `flexlink inverse`: `t,q1,q2,q1_rigid,q2_rigid,f1,f2,f1_rigid,f2_rigid,tip_x,tip_y,w_tip,
/// slope_tip,delta,tip_error,iterations` ([`crate::inverse::InverseRow`]).
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InverseRecord {
    pub t: f64,
    pub q1: f64,
    pub q2: f64,
    pub q1_rigid: f64,
    pub q2_rigid: f64,
    pub f1: f64,
    pub f2: f64,
    pub f1_rigid: f64,
    pub f2_rigid: f64,
    pub tip_x: f64,
    pub tip_y: f64,
    pub w_tip: f64,
    pub slope_tip: f64,
    pub delta: f64,
    pub tip_error: f64,
    pub iterations: usize,
}

impl From<&crate::inverse::InverseRow> for InverseRecord {
    fn from(r: &crate::inverse::InverseRow) -> InverseRecord {
        InverseRecord {
            t: r.t,
            q1: r.q[0],
            q2: r.q[1],
            q1_rigid: r.q_rigid[0],
            q2_rigid: r.q_rigid[1],
            f1: r.f[0],
            f2: r.f[1],
            f1_rigid: r.f_rigid[0],
            f2_rigid: r.f_rigid[1],
            tip_x: r.tip[0],
            tip_y: r.tip[1],
            w_tip: r.w_tip,
            slope_tip: r.slope_tip,
            delta: r.delta,
            tip_error: r.tip_error,
            iterations: r.iterations,
        }
    }
}

/// `t,f1,f2`: joint forces, row i held over (t_{i−1}, t_i] \[s; N or N·m\]. What
/// `simulate --forces` reads (further columns are ignored, so an `inverse` output replays as
/// it is) and `inverse --pre` writes.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceRecord {
    pub t: f64,
    pub f1: f64,
    pub f2: f64,
}

/// The table of `rows` as CSV text with its header (the header alone for no rows), or
/// [`TableError::NonFinite`] naming the first non-finite value's column and its row's time
/// (the column `t`, where the table has one).
pub fn to_csv<R: Serialize + Default>(rows: &[R]) -> Result<Vec<u8>, TableError> {
    let csv_err = |e: csv::Error| TableError::Csv(e.to_string());
    let mut w = csv::Writer::from_writer(vec![]);
    if rows.is_empty() {
        w.serialize(R::default()).map_err(csv_err)?;
        let text = w.into_inner().map_err(|e| TableError::Csv(e.to_string()))?;
        let header = text.split(|&b| b == b'\n').next().unwrap_or(&[]);
        return Ok([header, b"\n"].concat());
    }
    for r in rows {
        w.serialize(r).map_err(csv_err)?;
    }
    let text = w.into_inner().map_err(|e| TableError::Csv(e.to_string()))?;
    check_finite(&text)?;
    Ok(text)
}

/// Checks that no cell of a CSV table written by the `csv` crate is a non-finite number (its
/// `ryu` writes them as `NaN`, `inf`, `-inf`).
fn check_finite(text: &[u8]) -> Result<(), TableError> {
    let mut r = csv::Reader::from_reader(text);
    let header = r
        .headers()
        .map_err(|e| TableError::Csv(e.to_string()))?
        .clone();
    let t_col = header.iter().position(|h| h == "t");
    for rec in r.records() {
        let rec = rec.map_err(|e| TableError::Csv(e.to_string()))?;
        if let Some(k) = rec.iter().position(|c| matches!(c, "NaN" | "inf" | "-inf")) {
            let t = t_col
                .and_then(|c| rec.get(c))
                .and_then(|c| c.parse().ok())
                .unwrap_or(f64::NAN);
            return Err(TableError::NonFinite {
                column: header.get(k).unwrap_or("?").to_string(),
                t,
            });
        }
    }
    Ok(())
}

/// Reads a CSV file's records of type `R` (by header name; further columns are ignored),
/// naming the file and the line of a record that does not read.
pub fn read_csv<R: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<Vec<R>, TableError> {
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rows = vec![];
    for rec in r.deserialize() {
        rows.push(rec.map_err(|e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            TableError::Csv(format!("{file}: line {line}: {}", short_csv_error(&e)))
        })?);
    }
    Ok(rows)
}

/// The `csv` crate's message without its position (the caller names the line).
fn short_csv_error(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => match err.field() {
            Some(_) => err.kind().to_string(),
            None => err.to_string(),
        },
        _ => e.to_string(),
    }
}
