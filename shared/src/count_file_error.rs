//! Why a sample counter could not be opened.

use std::path::PathBuf;

/// Why [`SampleCounter::create`](crate::SampleCounter::create) or
/// [`SampleCountView::open`](crate::SampleCountView::open) failed.
#[derive(Debug, thiserror::Error)]
pub enum SampleCounterError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a sample counter.
    #[error("{path} is not a sample counter: {reason}")]
    NotACounter {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}
