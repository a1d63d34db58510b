//! Why a configuration cannot be used.

use crate::layout::LayoutError;

/// A config value that cannot be used, naming the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}")]
    Read {
        /// The file.
        path: String,
        /// Why (the error's source, so that a chain prints it once).
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML for this schema.
    #[error("config file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (names the line and the field).
        message: String,
    },
    /// A field is out of range.
    #[error("{field} = {value}: {reason}")]
    Field {
        /// Dotted field name, e.g. `replay.capacity_mib`.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// The layout is invalid.
    #[error(transparent)]
    Layout(#[from] LayoutError),
}

/// The error of field `field`, whose value `value` breaks `reason`.
pub(crate) fn field_err(
    field: &'static str,
    value: impl ToString,
    reason: impl Into<String>,
) -> ConfigError {
    ConfigError::Field {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}
