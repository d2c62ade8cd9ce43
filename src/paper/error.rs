//! The paper check's errors.

use super::formula::FormulaError;

/// Errors of the paper check: a table that does not load, or a closed form that disagrees with
/// the AD matrix (a defect of the tables, never of user input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// A table file is not valid TOML of the expected shape.
    #[error("derivations/{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A table entry is inconsistent.
    #[error("derivations/{file}: entry `{entry}`: {what}")]
    Table {
        /// The file.
        file: String,
        /// The entry (empty for the whole file).
        entry: String,
        /// What is wrong.
        what: String,
    },
    /// A formula does not parse.
    #[error("derivations/{file}: entry `{entry}`: {cause}")]
    Formula {
        /// The file.
        file: String,
        /// The entry.
        entry: String,
        /// The parse error.
        cause: FormulaError,
    },
    /// A check state names an element the model does not have.
    #[error("check state has j = {j} outside 1..={elements}")]
    State {
        /// j.
        j: usize,
        /// n.
        elements: usize,
    },
    /// A corrected closed form disagrees with the AD element matrix.
    #[error("corrected closed form of `{name}` is off by {relative_error:e} of max|M_j|")]
    Derivation {
        /// The entry.
        name: String,
        /// The largest |closed form − AD| / max|M_j| over the check states.
        relative_error: f64,
    },
}
