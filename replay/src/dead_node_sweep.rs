//! Removing what iceoryx2's own dead-node cleanup leaves of a run's dead processes: a node
//! whose process was killed while it was being created, or while another process was
//! cleaning it up, has lost its details file and is no longer listed as a node, so nothing
//! removes its monitor files and its node directory.

use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use sacnav_shared::RunIpc;

/// The monitor files of a node, after `<prefix><node id>`.
const MONITOR_SUFFIXES: [&str; 3] = [
    ".node_monitor",
    ".node_monitor_context",
    ".node_monitor_owner_lock",
];

/// Whether some process holds a lock on `file` (iceoryx2 keeps a write lock on a node's
/// owner-lock file for as long as the node's process lives).
fn locked(file: &Path) -> bool {
    let Ok(f) = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(file)
    else {
        // A file that cannot be opened is not ours to judge.
        return true;
    };
    // SAFETY: `flock` is plain old data; zeroed is a valid value for every field.
    let mut query: libc::flock = unsafe { std::mem::zeroed() };
    query.l_type = libc::F_WRLCK as libc::c_short;
    query.l_whence = libc::SEEK_SET as libc::c_short;
    // SAFETY: fcntl(F_GETLK) on a file descriptor that `f` owns for the whole call, with a
    // pointer to a live, initialised `flock`; it only reads the descriptor's lock state.
    let rc = unsafe { libc::fcntl(f.as_raw_fd(), libc::F_GETLK, &mut query) };
    rc != 0 || query.l_type != libc::F_UNLCK as libc::c_short
}

/// Removes the monitor files and node directory of every node of `run` whose owner lock no
/// process holds; the paths removed. Meant for when the run's processes have stopped (the
/// replay as it stops, `clean`): a node being created this instant holds no lock yet.
pub fn sweep_dead_nodes(run: &RunIpc) -> Vec<PathBuf> {
    let nodes = PathBuf::from(run.config().global.root_path().to_string()).join("nodes");
    let prefix = run.prefix();
    let Ok(entries) = std::fs::read_dir(&nodes) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(id) = name
            .strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix(".node_monitor_owner_lock"))
        else {
            continue;
        };
        if locked(&entry.path()) {
            continue;
        }
        let dir = nodes.join(id);
        if let Ok(files) = std::fs::read_dir(&dir) {
            for f in files.flatten() {
                if f.file_name().to_string_lossy().starts_with(prefix)
                    && std::fs::remove_file(f.path()).is_ok()
                {
                    removed.push(f.path());
                }
            }
            // Only once empty: a directory that holds another run's files is left to it.
            if std::fs::remove_dir(&dir).is_ok() {
                removed.push(dir);
            }
        }
        for suffix in MONITOR_SUFFIXES {
            let path = nodes.join(format!("{prefix}{id}{suffix}"));
            if std::fs::remove_file(&path).is_ok() {
                removed.push(path);
            }
        }
    }
    removed
}
