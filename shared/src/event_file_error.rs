//! Why an event file could not be opened or written.

use std::path::PathBuf;

/// Why [`EventFile::open`](crate::EventFile::open) or
/// [`EventFile::write_scalars`](crate::EventFile::write_scalars) failed.
#[derive(Debug, thiserror::Error)]
pub enum EventFileError {
    /// A file operation failed.
    #[error("TensorBoard event file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}
