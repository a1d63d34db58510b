//! The supervisor's records: to the terminal and to the run's `logs/launch.log`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use clap::ValueEnum;
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::writer::MakeWriterExt;

/// The records' form.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// One readable line a record.
    #[default]
    Text,
    /// One JSON object a record.
    Json,
}

/// The filter when `RUST_LOG` is not set: the supervisor's own records (its library's and
/// its binary's, `sacnav`) from `info`, the other libraries' from `warn`.
pub const DEFAULT_FILTER: &str = "warn,sacnav_supervisor=info,sacnav=info";

/// Why the records cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum LoggingError {
    /// The log file cannot be opened.
    #[error("opening {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// `RUST_LOG` is not a filter.
    #[error("RUST_LOG: {0}")]
    Filter(#[from] tracing_subscriber::filter::ParseError),
    /// A subscriber was set already.
    #[error("records already go elsewhere: {0}")]
    Set(String),
}

/// Sends every record of this process to standard error and appends it to `file`, filtered
/// by `RUST_LOG` (else [`DEFAULT_FILTER`]), as text or JSON lines.
///
/// # Errors
/// [`LoggingError`] when `file` cannot be opened, `RUST_LOG` does not parse or records
/// already have a subscriber.
pub fn init_logging(file: &Path, format: LogFormat) -> Result<(), LoggingError> {
    let log = crate::supervised::append(file).map_err(|source| LoggingError::Open {
        path: file.to_path_buf(),
        source,
    })?;
    let filter = match std::env::var("RUST_LOG") {
        Ok(spec) if !spec.is_empty() => EnvFilter::try_new(spec)?,
        _ => EnvFilter::new(DEFAULT_FILTER),
    };
    let writer = std::io::stderr.and(Mutex::new(log));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false)
        .with_ansi(false)
        .with_writer(writer);
    let set = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
    set.map_err(|err| LoggingError::Set(err.to_string()))
}
