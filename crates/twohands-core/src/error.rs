//! One error type for the whole core; every variant names the offending field and value.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("malformed URDF {origin}: {message}")]
    Urdf { origin: String, message: String },
    #[error("invalid robot config {origin}: {field}: {message}")]
    Config { origin: String, field: String, message: String },
    #[error("invalid input: {field}: {message}")]
    InvalidInput { field: String, message: String },
    #[error("{field}: expected {expected}, got {got}")]
    Shape { field: String, expected: String, got: String },
    #[error("unknown {what} '{name}'{hint}")]
    Unknown { what: &'static str, name: String, hint: String },
    #[error("invalid data file {path}: {message}")]
    DataFile { path: String, message: String },
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidInput { field: field.into(), message: message.into() }
    }

    pub fn shape(field: impl Into<String>, expected: impl Into<String>, got: impl Into<String>) -> Self {
        Error::Shape { field: field.into(), expected: expected.into(), got: got.into() }
    }
}

/// Rejects NaN and infinities, naming the first bad entry so the user can find it.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(format!("{field}[{i}]"), format!("must be finite, got {}", values[i]))),
    }
}
