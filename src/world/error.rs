//! The one error type of world loading: every message names the file, the place in it
//! (line:column, where there is one) and the field.

use std::fmt;
use std::path::PathBuf;

/// A value a world was refused for, at its place: a file (with line:column) or the
/// command line, the field, and what it must be.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// File path, built-in name (`<builtin circle>`) or `command line`.
    pub origin: String,
    /// 1-based line and column, where known.
    pub location: Option<(usize, usize)>,
    /// Dotted field path (`tracker.kx`) or flag (`--to`), where known.
    pub field: Option<String>,
    /// What is wrong, and what it must be.
    pub message: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some((line, col)) = self.location {
            write!(f, ":{line}:{col}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Why a world cannot be loaded: every message names the file and, where it can, the
/// place and the field.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The world file cannot be read.
    #[error("{}: cannot read world file", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A value the world was refused for, at its place.
    #[error("{0}")]
    Bad(FieldError),
    /// A name that is neither a file nor a built-in world.
    #[error("`{name}` is neither a world file nor a built-in world (built-ins: {known})")]
    UnknownBuiltin {
        /// The name given.
        name: String,
        /// The built-in worlds' names, listed.
        known: String,
    },
}

impl WorldError {
    /// An invalid value given on the command line.
    pub fn flag(flag: &str, message: impl Into<String>) -> Self {
        WorldError::Bad(FieldError {
            origin: "command line".into(),
            location: None,
            field: Some(flag.into()),
            message: message.into(),
        })
    }
}
