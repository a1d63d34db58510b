//! Why a store could not be opened or created.

use std::path::{Path, PathBuf};

use crate::format::INDEX_FILE;

/// Why a store could not be opened or created.
#[derive(Debug, thiserror::Error)]
pub enum StoreOpenError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Space for the shards could not be reserved.
    #[error(
        "{path}: cannot reserve {bytes} bytes ({source}); free space or lower replay.capacity_mib"
    )]
    NoSpace {
        /// The file.
        path: PathBuf,
        /// Bytes requested.
        bytes: u64,
        /// Why.
        source: std::io::Error,
    },
    /// The file system of the shards has less free space than the store needs.
    #[error(
        "replay.capacity_mib = {capacity_mib} needs {needed_mib} MiB for the store in {dir}, but its file system has {free_mib} MiB free; lower replay.capacity_mib or free space (for /dev/shm, a tmpfs: mount -o remount,size=… /dev/shm)"
    )]
    TooLarge {
        /// The shard directory.
        dir: PathBuf,
        /// The configured capacity.
        capacity_mib: u64,
        /// MiB the index and the shards take.
        needed_mib: u64,
        /// MiB free for this user there.
        free_mib: u64,
    },
    /// A file is not a store file of this format.
    #[error("{path} is not a sacnav store file: {reason}")]
    NotAStore {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The store was written with other settings.
    #[error(
        "store in {dir} has {field} = {stored}, the configuration asks for {configured}; use another run directory or remove this one"
    )]
    Mismatch {
        /// The store directory.
        dir: PathBuf,
        /// Which setting.
        field: &'static str,
        /// What the store has.
        stored: String,
        /// What the configuration has.
        configured: String,
    },
    /// No store exists in the run directory.
    #[error("no replay store in {0} (expected {0}/shards/{INDEX_FILE}); has a replay run there?")]
    Missing(PathBuf),
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StoreOpenError + '_ {
    move |source| StoreOpenError::Io {
        path: path.to_path_buf(),
        source,
    }
}
