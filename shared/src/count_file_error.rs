//! Why a count file could not be opened.

use std::path::PathBuf;

/// Why [`CountFile::create`](crate::CountFile::create) or
/// [`CountView::open`](crate::CountView::open) failed.
#[derive(Debug, thiserror::Error)]
pub enum CountFileError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a count file.
    #[error("{path} is not a count file: {reason}")]
    NotACountFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}
