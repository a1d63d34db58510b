//! Removing what a run's processes leave behind: their iceoryx2 files and, unless kept, the
//! shards.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use sacnav_shared::{RunDir, RunIpc, RunIpcError};

/// Why a run directory could not be cleaned.
#[derive(Debug, thiserror::Error)]
pub enum CleanError {
    /// A replay still writes the store (it holds the writer's lock).
    #[error("a replay is still running in {0}")]
    ReplayRunning(PathBuf),
    /// The run's iceoryx2 resources could not be opened.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The shards could not be removed.
    #[error("removing the store of {dir}: {source}")]
    Store {
        /// The run directory.
        dir: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
}

/// How long a replay that holds the store's lock may take to go (one just sent SIGKILL is
/// still exiting) before the clean is refused.
const WRITER_GONE_WITHIN: Duration = Duration::from_secs(3);

/// Removes the iceoryx2 files that the run's dead processes left behind and, unless
/// `keep_shards`, the shards (with the `/dev/shm` directory behind a `shards` symlink). A
/// directory that does not exist is clean already; one whose replay still runs (3 s after
/// the call) is refused.
///
/// # Errors
/// [`CleanError`] when a replay runs there, its iceoryx2 resources cannot be opened or its
/// shards cannot be removed.
pub fn clean_run_dir(dir: &Path, keep_shards: bool) -> Result<(), CleanError> {
    if !dir.is_dir() {
        return Ok(());
    }
    let shards = RunDir::new(dir).shards();
    let since = Instant::now();
    while sacnav_store::writer_is_running(&shards) {
        if since.elapsed() >= WRITER_GONE_WITHIN {
            return Err(CleanError::ReplayRunning(dir.to_path_buf()));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let run = RunIpc::for_dir(dir)?;
    let node = run.node("clean")?;
    RunIpc::cleanup_dead_nodes(&node);
    drop(node);
    crate::dead_node_sweep::sweep_dead_nodes(&run);
    if !keep_shards {
        sacnav_store::remove_store(dir).map_err(|source| CleanError::Store {
            dir: dir.to_path_buf(),
            source,
        })?;
    }
    for path in run.leftover_files() {
        // Best effort: a file another cleaner removed first is gone either way.
        let _ = std::fs::remove_file(&path).or_else(|_| std::fs::remove_dir_all(&path));
    }
    Ok(())
}
