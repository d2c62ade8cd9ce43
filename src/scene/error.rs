//! Errors of reading a scene file (SPEC §3).
//!
//! Every message is one line that starts with the file and names the dotted key, e.g.
//! ``cpr.toml: key `link2.length`: must be > 0 (got -0.8)``.

use crate::expr::ExprError;

use crate::robot::Configuration;

/// Why a scene could not be read. `file` is the path (or the name given to
/// [`Scene::from_str`](super::Scene::from_str)); `key` the full dotted key, e.g. `link2.length`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {message}")]
    Io {
        /// the path
        file: String,
        /// the operating system's reason
        message: String,
    },
    /// The file is not valid UTF-8 (TOML is UTF-8).
    #[error(
        "{file}:{line}:{column}: the file is not valid UTF-8: byte 0x{byte:02x} at byte offset {offset}"
    )]
    InvalidUtf8 {
        /// the path
        file: String,
        /// 1-based line of the first invalid byte
        line: usize,
        /// 1-based column (in characters) of the first invalid byte on its line
        column: usize,
        /// 0-based byte offset of the first invalid byte in the file
        offset: usize,
        /// the byte itself
        byte: u8,
    },
    /// The text is not valid TOML.
    #[error("{file}:{line}:{column}: TOML syntax error: {message}")]
    Toml {
        /// the path
        file: String,
        /// 1-based line of the error (0 if unknown)
        line: usize,
        /// 1-based column of the error (0 if unknown)
        column: usize,
        /// the parser's message, on one line
        message: String,
    },
    /// A key (or section) the scene format does not have.
    #[error("{file}: unknown key `{key}` (allowed here: {})", .allowed.join(", "))]
    UnknownKey {
        /// the path
        file: String,
        /// the dotted key
        key: String,
        /// the keys allowed at that level
        allowed: Vec<&'static str>,
    },
    /// A required key is absent.
    #[error("{file}: missing required key `{key}`")]
    MissingKey {
        /// the path
        file: String,
        /// the dotted key
        key: String,
    },
    /// A value of the wrong TOML type (or an array of the wrong length).
    #[error("{file}: key `{key}`: expected {expected}, found {found}")]
    WrongType {
        /// the path
        file: String,
        /// the dotted key (array elements as `key[i]`)
        key: String,
        /// what the key takes, e.g. "a number", "an array of 2 numbers"
        expected: &'static str,
        /// what the file gives, e.g. "a string", "an array of 3 values"
        found: String,
    },
    /// A key that the scene's configuration does not use (β0 in a PR scene).
    #[error("{file}: key `{key}` is not used by configuration {configuration}")]
    NotUsed {
        /// the path
        file: String,
        /// the dotted key
        key: String,
        /// the scene's configuration
        configuration: Configuration,
    },
    /// A number outside its physical range (a length ≤ 0, a negative mass, NaN, ...).
    #[error("{file}: key `{key}`: {requirement} (got {value})")]
    NonPhysical {
        /// the path
        file: String,
        /// the dotted key
        key: String,
        /// the rule, e.g. "must be > 0"
        requirement: String,
        /// the offending value (integers converted)
        value: f64,
    },
    /// An expression that does not parse.
    #[error("{file}: key `{key}`: bad expression: {error}")]
    BadExpression {
        /// the path
        file: String,
        /// the dotted key
        key: String,
        /// the parser's error
        error: ExprError,
    },
    /// A value of the right type that is not one of the allowed choices, or keys that do not
    /// go together.
    #[error("{file}: key `{key}`: {message}")]
    BadValue {
        /// the path
        file: String,
        /// the dotted key
        key: String,
        /// what is wrong and what is allowed
        message: String,
    },
}

impl SceneError {
    /// The file (path or name) the error is about.
    pub fn file(&self) -> &str {
        match self {
            SceneError::Io { file, .. }
            | SceneError::InvalidUtf8 { file, .. }
            | SceneError::Toml { file, .. }
            | SceneError::UnknownKey { file, .. }
            | SceneError::MissingKey { file, .. }
            | SceneError::WrongType { file, .. }
            | SceneError::NotUsed { file, .. }
            | SceneError::NonPhysical { file, .. }
            | SceneError::BadExpression { file, .. }
            | SceneError::BadValue { file, .. } => file,
        }
    }

    /// The dotted key the error is about, if it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            SceneError::Io { .. } | SceneError::InvalidUtf8 { .. } | SceneError::Toml { .. } => {
                None
            }
            SceneError::UnknownKey { key, .. }
            | SceneError::MissingKey { key, .. }
            | SceneError::WrongType { key, .. }
            | SceneError::NotUsed { key, .. }
            | SceneError::NonPhysical { key, .. }
            | SceneError::BadExpression { key, .. }
            | SceneError::BadValue { key, .. } => Some(key),
        }
    }
}
