//! Where a run's shards live: the run directory's `shards` folder or a `/dev/shm` directory
//! behind a `shards` symlink, the writer lock, orphan removal.

use std::fs::{DirBuilder, File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use sacnav_shared::{RunDir, StorageKind};

use crate::format::{INDEX_FILE, RUN_DIR_FILE, WRITER_LOCK_FILE};
use crate::store_open_error::{StoreOpenError, io_err};

/// The shard directory of a run directory, created (with its `/dev/shm` target and the
/// `shards` symlink for [`StorageKind::Shm`]) if needed.
pub fn prepare_shard_dir(run_dir: &Path, storage: StorageKind) -> Result<PathBuf, StoreOpenError> {
    let link = RunDir::new(run_dir).shards();
    match storage {
        StorageKind::Dir => {
            if link.is_symlink() {
                return Err(StoreOpenError::Mismatch {
                    dir: link,
                    field: "replay.storage",
                    stored: "shm (a symlink to /dev/shm)".into(),
                    configured: "dir".into(),
                });
            }
            private_dir(&link)?;
            Ok(link)
        }
        StorageKind::Shm => {
            let canonical = run_dir.canonicalize().map_err(io_err(run_dir))?;
            let target = RunDir::shm_shards_for(&canonical);
            private_dir(&target)?;
            // A back-reference, so `remove_orphans` can tell when the run directory is gone.
            let back = target.join(RUN_DIR_FILE);
            private_file(&back, true)
                .and_then(|mut f| f.write_all(canonical.as_os_str().as_encoded_bytes()))
                .map_err(io_err(&back))?;
            if link.is_symlink() {
                let current = std::fs::read_link(&link).map_err(io_err(&link))?;
                if current != target {
                    std::fs::remove_file(&link).map_err(io_err(&link))?;
                    std::os::unix::fs::symlink(&target, &link).map_err(io_err(&link))?;
                }
            } else if link.exists() {
                return Err(StoreOpenError::Mismatch {
                    dir: link,
                    field: "replay.storage",
                    stored: "dir (a directory in the run directory)".into(),
                    configured: "shm".into(),
                });
            } else {
                std::os::unix::fs::symlink(&target, &link).map_err(io_err(&link))?;
            }
            Ok(target)
        }
    }
}

/// Creates `dir` (and missing parents) readable by its owner only (`0700`).
fn private_dir(dir: &Path) -> Result<(), StoreOpenError> {
    DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(io_err(dir))
}

/// Opens `path` for writing, made readable by its owner only (`0600`) if it is created;
/// `truncate` empties an existing file.
pub(crate) fn private_file(path: &Path, truncate: bool) -> std::io::Result<File> {
    OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(truncate)
        .mode(0o600)
        .open(path)
}

/// Removes the `/dev/shm` shard directories whose run directory no longer exists and that no
/// replay is writing. Returns the directories removed.
pub fn remove_orphans() -> std::io::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    let (parent, prefix) = RunDir::shm_shards_parent();
    for entry in std::fs::read_dir(parent)?.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(prefix) {
            continue;
        }
        let dir = entry.path();
        // Without a back-reference the directory is being created right now: leave it.
        let Ok(owner) = std::fs::read(dir.join(RUN_DIR_FILE)) else {
            continue;
        };
        let run_dir = PathBuf::from(String::from_utf8_lossy(&owner).into_owned());
        if run_dir.is_dir() || writer_is_running(&dir) {
            continue;
        }
        std::fs::remove_dir_all(&dir)?;
        removed.push(dir);
        // The run's iceoryx2 leftovers (its processes are gone with the directory).
        if let Ok(run) = sacnav_shared::RunIpc::for_canonical_dir(&run_dir) {
            for path in run.leftover_files() {
                if std::fs::remove_file(&path).is_ok() {
                    removed.push(path);
                }
            }
        }
    }
    Ok(removed)
}

/// Whether a replay holds the writer lock of shard directory `dir`.
pub fn writer_is_running(dir: &Path) -> bool {
    let Ok(file) = File::open(dir.join(WRITER_LOCK_FILE)) else {
        return false;
    };
    // The lock, if this takes it, is released when `file` drops.
    matches!(file.try_lock(), Err(std::fs::TryLockError::WouldBlock))
}

/// The shard directory of an existing run directory.
pub fn existing_shard_dir(run_dir: &Path) -> Result<PathBuf, StoreOpenError> {
    let dir = RunDir::new(run_dir).shards();
    if dir.join(INDEX_FILE).is_file() {
        Ok(dir)
    } else if dir.join(INDEX_FILE).exists() || dir.is_dir() || dir.is_symlink() || run_dir.is_dir()
    {
        Err(StoreOpenError::Missing(run_dir.to_path_buf()))
    } else {
        Err(StoreOpenError::Io {
            path: run_dir.to_path_buf(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        })
    }
}

/// Removes a run's shard files (and the `/dev/shm` directory behind the symlink).
pub fn remove_store(run_dir: &Path) -> std::io::Result<()> {
    let link = RunDir::new(run_dir).shards();
    if link.is_symlink() {
        let target = std::fs::read_link(&link)?;
        if target.exists() {
            std::fs::remove_dir_all(&target)?;
        }
        std::fs::remove_file(&link)
    } else if link.exists() {
        std::fs::remove_dir_all(&link)
    } else {
        Ok(())
    }
}
