//! What sacnav's runs hold in shared memory and in iceoryx2's state directory, taken before a
//! test or benchmark command and compared after it: whatever a run that started in between
//! left there is a leftover.
//!
//! A run's files are known by their names: iceoryx2's start with the run's prefix
//! (`snv` and 12 hex digits, [`sacnav_shared::RunIpc::prefix`]), the store's shard directory
//! is `sacnav-shards-<hash>`; iceoryx2's node directories (`<root>/nodes/<node id>`) carry
//! the prefix in the files inside, and one it emptied but did not remove is counted too.
//! Runs already there when the snapshot was taken (a training beside the tests) are not
//! counted, whatever they add later.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Where shared-memory files live.
pub const SHM_DIR: &str = "/dev/shm";

/// The runs and node directories present at one moment.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShmSnapshot {
    /// Owners of the files then: run prefixes (`snv…_`) and shard directory names.
    pub owners: BTreeSet<String>,
    /// iceoryx2 node directories then (their names).
    pub node_dirs: BTreeSet<String>,
}

/// The run a shared-memory or iceoryx2 file name belongs to, if it is one of sacnav's.
pub fn owner_of(name: &str) -> Option<String> {
    if name.starts_with("sacnav-shards-") {
        return Some(name.to_string());
    }
    let rest = name.strip_prefix("snv")?;
    let hex = rest.get(..12)?;
    (hex.bytes().all(|b| b.is_ascii_hexdigit()) && rest.as_bytes().get(12) == Some(&b'_'))
        .then(|| format!("snv{hex}_"))
}

/// The owners (as [`owner_of`] names them) of the runs in `dirs`, each an existing run
/// directory: its iceoryx2 prefix and its `/dev/shm` shard directory's name.
pub fn owners_of_dirs(dirs: &[PathBuf]) -> BTreeSet<String> {
    let mut owners = BTreeSet::new();
    for dir in dirs {
        let Ok(canonical) = dir.canonicalize() else {
            continue;
        };
        if let Ok(run) = sacnav_shared::RunIpc::for_canonical_dir(&canonical) {
            owners.insert(run.prefix().to_string());
        }
        let shards = sacnav_shared::RunDir::shm_shards_for(&canonical);
        if let Some(name) = shards.file_name() {
            owners.insert(name.to_string_lossy().into_owned());
        }
    }
    owners
}

/// What the runs whose owners are `owners` (see [`owners_of_dirs`]) hold in `/dev/shm` and
/// iceoryx2's directory now (sorted): a command that knows its own run directories asks
/// this, so that runs others started meanwhile are not counted.
pub fn held_by(owners: &BTreeSet<String>) -> Vec<PathBuf> {
    held_by_in(owners, Path::new(SHM_DIR), &iceoryx2_root())
}

/// [`held_by`] with shared memory in `shm` and iceoryx2's state under `root`.
pub fn held_by_in(owners: &BTreeSet<String>, shm: &Path, root: &Path) -> Vec<PathBuf> {
    owned_entries(shm, root)
        .into_iter()
        .filter(|(owner, _)| owners.contains(owner))
        .map(|(_, path)| path)
        .collect()
}

/// iceoryx2's state directory (the default config's root path, where the run's configs put
/// it too).
pub fn iceoryx2_root() -> PathBuf {
    PathBuf::from(
        iceoryx2::config::Config::default()
            .global
            .root_path()
            .to_string(),
    )
}

fn names(dir: &Path) -> Vec<(String, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .collect()
}

/// Every entry of sacnav's in `shm` and under iceoryx2's `root`, with its owner.
fn owned_entries(shm: &Path, root: &Path) -> Vec<(String, PathBuf)> {
    let mut found = Vec::new();
    let mut dirs = vec![shm.to_path_buf(), root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for (name, path) in names(&dir) {
            if let Some(owner) = owner_of(&name) {
                found.push((owner, path));
            } else if path.is_dir() && !path.starts_with(shm) {
                dirs.push(path);
            }
        }
    }
    found.sort();
    found
}

impl ShmSnapshot {
    /// What is there now.
    pub fn take() -> Self {
        Self::take_in(Path::new(SHM_DIR), &iceoryx2_root())
    }

    /// What is there now, with shared memory in `shm` and iceoryx2's state under `root`.
    pub fn take_in(shm: &Path, root: &Path) -> Self {
        Self {
            owners: owned_entries(shm, root)
                .into_iter()
                .map(|(o, _)| o)
                .collect(),
            node_dirs: names(&root.join("nodes"))
                .into_iter()
                .map(|(n, _)| n)
                .collect(),
        }
    }

    /// What runs that were not there at the snapshot left: their files and directories, and
    /// node directories that are new and empty (sorted).
    pub fn left_since(&self) -> Vec<PathBuf> {
        self.left_in(Path::new(SHM_DIR), &iceoryx2_root())
    }

    /// [`ShmSnapshot::left_since`] with shared memory in `shm` and iceoryx2's state under
    /// `root`.
    pub fn left_in(&self, shm: &Path, root: &Path) -> Vec<PathBuf> {
        let mut left: Vec<PathBuf> = owned_entries(shm, root)
            .into_iter()
            .filter(|(owner, _)| !self.owners.contains(owner))
            .map(|(_, path)| path)
            .collect();
        for (name, path) in names(&root.join("nodes")) {
            let empty = std::fs::read_dir(&path).is_ok_and(|mut d| d.next().is_none());
            if empty && !self.node_dirs.contains(&name) {
                left.push(path);
            }
        }
        left.sort();
        left
    }
}
