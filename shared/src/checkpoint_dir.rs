//! Checkpoint directories: written whole under a temporary name, marked complete, then
//! renamed into place, so a reader never sees a half-written one.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The files of one learner checkpoint directory (`ckpt-<updates>`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckpointDir {
    root: PathBuf,
}

impl CheckpointDir {
    /// Prefix of checkpoint directory names (the update count, zero-padded, follows).
    pub const PREFIX: &'static str = "ckpt-";
    /// Prefix of a checkpoint still being written.
    pub const TMP_PREFIX: &'static str = ".tmp-";

    /// The checkpoint at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The name of checkpoint `updates`.
    pub fn name(updates: u64) -> String {
        format!("{}{updates:012}", Self::PREFIX)
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The update count in the directory's name (`ckpt-<updates>`), if it has that form.
    pub fn updates(&self) -> Option<u64> {
        self.root
            .file_name()?
            .to_str()?
            .strip_prefix(Self::PREFIX)?
            .parse()
            .ok()
    }

    /// The marker written last: a checkpoint without it is incomplete.
    pub fn complete_marker(&self) -> PathBuf {
        self.root.join("COMPLETE")
    }

    /// Whether the checkpoint is complete.
    pub fn is_complete(&self) -> bool {
        self.complete_marker().is_file()
    }

    /// A record file of the learner (`name` without extension: `critic`, `actor`, `target`,
    /// `temperature`, `critic_opt`, `actor_opt`, `alpha_opt`).
    pub fn record(&self, name: &str) -> PathBuf {
        self.root.join(format!("{name}.bpk"))
    }

    /// The critic (its encoder is the one the actor acts with).
    pub fn critic(&self) -> PathBuf {
        self.record("critic")
    }

    /// The actor's head.
    pub fn actor(&self) -> PathBuf {
        self.record("actor")
    }

    /// SAC's counters and temperature.
    pub fn sac_state(&self) -> PathBuf {
        self.root.join("sac.json")
    }

    /// The training loop's counters.
    pub fn learner_state(&self) -> PathBuf {
        self.root.join("learner.json")
    }
}

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// burn could not write or read a record.
    #[error("{path}: {message}")]
    Record {
        /// The record file.
        path: PathBuf,
        /// burn's message.
        message: String,
    },
    /// The checkpoint's state file is unreadable.
    #[error("{path}: {message}")]
    State {
        /// The state file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes checkpoint `updates` into `root`: `fill` writes the files into a fresh temporary
/// directory, then every file is synced, the completion marker written and synced, and the
/// directory renamed to `ckpt-<updates>`; at most `keep` complete checkpoints remain.
/// Returns the checkpoint's directory.
pub fn write_checkpoint(
    root: &Path,
    updates: u64,
    keep: usize,
    fill: impl FnOnce(&Path) -> Result<(), CheckpointError>,
) -> Result<PathBuf, CheckpointError> {
    std::fs::create_dir_all(root).map_err(io(root))?;
    let name = CheckpointDir::name(updates);
    let tmp = root.join(format!("{}{name}", CheckpointDir::TMP_PREFIX));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    std::fs::create_dir(&tmp).map_err(io(&tmp))?;
    fill(&tmp)?;
    for entry in std::fs::read_dir(&tmp).map_err(io(&tmp))? {
        let path = entry.map_err(io(&tmp))?.path();
        File::open(&path)
            .and_then(|f| f.sync_all())
            .map_err(io(&path))?;
    }
    let marker = CheckpointDir::new(&tmp).complete_marker();
    let mut f = File::create(&marker).map_err(io(&marker))?;
    f.write_all(name.as_bytes()).map_err(io(&marker))?;
    f.sync_all().map_err(io(&marker))?;
    let dst = root.join(&name);
    if dst.exists() {
        std::fs::remove_dir_all(&dst).map_err(io(&dst))?;
    }
    std::fs::rename(&tmp, &dst).map_err(io(&dst))?;
    File::open(root)
        .and_then(|d| d.sync_all())
        .map_err(io(root))?;
    let mut complete = complete_checkpoints(root)?;
    while complete.len() > keep.max(1) {
        let old = complete.remove(0);
        std::fs::remove_dir_all(&old).map_err(io(&old))?;
    }
    Ok(dst)
}

/// Copies the complete checkpoint `src` into `root` under its own name, as
/// [`write_checkpoint`] writes (whole under a temporary name, then renamed), keeping `keep`
/// checkpoints there. Returns the copy.
pub fn copy_checkpoint(src: &Path, root: &Path, keep: usize) -> Result<PathBuf, CheckpointError> {
    let from = CheckpointDir::new(src);
    let updates = from
        .updates()
        .filter(|_| from.is_complete())
        .ok_or_else(|| CheckpointError::State {
            path: src.to_path_buf(),
            message: "not a complete checkpoint named ckpt-<updates>".into(),
        })?;
    let marker = from.complete_marker();
    write_checkpoint(root, updates, keep, |tmp| {
        for entry in std::fs::read_dir(src).map_err(io(src))? {
            let path = entry.map_err(io(src))?.path();
            if path == marker || !path.is_file() {
                continue;
            }
            let Some(name) = path.file_name() else {
                continue;
            };
            std::fs::copy(&path, tmp.join(name)).map_err(io(&path))?;
        }
        Ok(())
    })
}

/// The complete checkpoints in `root`, oldest first. Half-written ones (no marker, or still
/// under a temporary name) are never listed.
pub fn complete_checkpoints(root: &Path) -> Result<Vec<PathBuf>, CheckpointError> {
    if !root.exists() {
        return Ok(Vec::new());
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(root).map_err(io(root))? {
        let path = entry.map_err(io(root))?.path();
        let is_checkpoint = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with(CheckpointDir::PREFIX));
        if is_checkpoint && CheckpointDir::new(&path).is_complete() {
            found.push(path);
        }
    }
    found.sort();
    Ok(found)
}

/// The newest complete checkpoint in `root`, if any.
pub fn latest_checkpoint(root: &Path) -> Result<Option<PathBuf>, CheckpointError> {
    Ok(complete_checkpoints(root)?.pop())
}

/// Removes what a killed writer left in `root`: temporary directories and checkpoint
/// directories without their completion marker. Returns what it removed.
pub fn remove_incomplete(root: &Path) -> Result<Vec<PathBuf>, CheckpointError> {
    let mut removed = Vec::new();
    if !root.exists() {
        return Ok(removed);
    }
    for entry in std::fs::read_dir(root).map_err(io(root))? {
        let path = entry.map_err(io(root))?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let half = name.starts_with(CheckpointDir::TMP_PREFIX)
            || (name.starts_with(CheckpointDir::PREFIX)
                && !CheckpointDir::new(&path).is_complete());
        if half && path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(io(&path))?;
            removed.push(path);
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_copy_is_a_complete_checkpoint_of_the_same_files() {
        let dir = tempfile::tempdir().unwrap();
        let src = write_checkpoint(&dir.path().join("a"), 7, 2, |tmp| {
            std::fs::write(tmp.join("actor.bpk"), b"weights").map_err(|e| CheckpointError::Io {
                path: tmp.to_path_buf(),
                source: e,
            })
        })
        .unwrap();
        let best = dir.path().join("best");
        let copy = copy_checkpoint(&src, &best, 1).unwrap();
        assert_eq!(copy, best.join("ckpt-000000000007"));
        assert!(CheckpointDir::new(&copy).is_complete());
        assert_eq!(std::fs::read(copy.join("actor.bpk")).unwrap(), b"weights");
        // Keeping one: a newer copy replaces it.
        let newer = write_checkpoint(&dir.path().join("a"), 9, 2, |_| Ok(())).unwrap();
        copy_checkpoint(&newer, &best, 1).unwrap();
        assert_eq!(
            complete_checkpoints(&best).unwrap(),
            [best.join("ckpt-000000000009")]
        );
        // An incomplete checkpoint is refused.
        std::fs::remove_file(CheckpointDir::new(&src).complete_marker()).unwrap();
        assert!(copy_checkpoint(&src, &best, 1).is_err());
    }

    #[test]
    fn the_update_count_comes_from_the_name() {
        let named = |updates| {
            CheckpointDir::new(
                Path::new("/run/learner/checkpoints").join(CheckpointDir::name(updates)),
            )
        };
        assert_eq!(named(0).updates(), Some(0));
        assert_eq!(named(3279).updates(), Some(3279));
        assert_eq!(
            CheckpointDir::new("/run/.tmp-ckpt-000000000001").updates(),
            None
        );
        assert_eq!(CheckpointDir::new("/run/ckpt-12x").updates(), None);
    }
}
