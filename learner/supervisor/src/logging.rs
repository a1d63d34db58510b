//! The supervisor's records: to the terminal and to the run's `logs/launch.log`, tagged
//! `sacnav`, as every sacnav process writes them ([`sacnav_shared::ProcessLog`]).

use std::path::Path;

use clap::ValueEnum;
use sacnav_shared::{LogInitError, ProcessLog};

/// The records' form, for the supervisor and (through `SACNAV_LOG_FORMAT`) every process it
/// starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// One readable line a record.
    #[default]
    Text,
    /// One JSON object a record.
    Json,
}

impl From<LogFormat> for sacnav_shared::LogFormat {
    fn from(format: LogFormat) -> Self {
        match format {
            LogFormat::Text => Self::Text,
            LogFormat::Json => Self::Json,
        }
    }
}

/// Sends every record of this process to standard error and appends it to `file`, filtered
/// by `RUST_LOG` (else [`sacnav_shared::DEFAULT_LOG_FILTER`]), as text or JSON lines.
///
/// # Errors
/// [`LogInitError`] when `file` cannot be opened, `RUST_LOG` does not parse or records
/// already have a subscriber.
pub fn init_logging(file: &Path, format: LogFormat) -> Result<(), LogInitError> {
    ProcessLog::new("sacnav")
        .format(format.into())
        .also_to(file)
        .init()
}
