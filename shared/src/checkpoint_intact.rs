//! The one rule for "the checkpoint to use": the newest complete checkpoint whose files match
//! their checksums. The learner resumes from it, the supervisor evaluates it and the soak
//! waits for it before killing the learner.

use std::path::{Path, PathBuf};

use crate::{CheckpointDir, CheckpointError, complete_checkpoints};

/// What [`newest_intact_checkpoint`] found in a checkpoint folder.
#[derive(Debug)]
pub struct IntactCheckpoint {
    /// The newest complete checkpoint whose files match their checksums, if any.
    pub newest: Option<PathBuf>,
    /// The complete checkpoints newer than it that are damaged, newest first, with why.
    pub passed_over: Vec<(PathBuf, CheckpointError)>,
}

impl IntactCheckpoint {
    /// The update count of [`Self::newest`] (0 when there is none).
    pub fn updates(&self) -> u64 {
        self.newest
            .as_deref()
            .and_then(|p| CheckpointDir::new(p).updates())
            .unwrap_or(0)
    }
}

/// The newest complete checkpoint in `root` whose files match their checksums
/// ([`CheckpointDir::verify`]); damaged ones newer than it are passed over and listed. A
/// folder that does not exist holds none.
///
/// # Errors
/// [`CheckpointError::Io`] when `root` cannot be listed.
pub fn newest_intact_checkpoint(root: &Path) -> Result<IntactCheckpoint, CheckpointError> {
    let mut passed_over = Vec::new();
    for ckpt in complete_checkpoints(root)?.into_iter().rev() {
        match CheckpointDir::new(&ckpt).verify() {
            Ok(()) => {
                return Ok(IntactCheckpoint {
                    newest: Some(ckpt),
                    passed_over,
                });
            }
            Err(e) => passed_over.push((ckpt, e)),
        }
    }
    Ok(IntactCheckpoint {
        newest: None,
        passed_over,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write_checkpoint;

    fn ckpt(root: &Path, updates: u64) -> PathBuf {
        write_checkpoint(root, updates, 10, |tmp| {
            let path = tmp.join("actor.bpk");
            std::fs::write(&path, [updates as u8; 64])
                .map_err(|source| CheckpointError::Io { path, source })
        })
        .unwrap()
    }

    #[test]
    fn the_newest_intact_checkpoint_passes_over_damaged_and_half_written_ones() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("checkpoints");
        let none = newest_intact_checkpoint(&root).unwrap();
        assert!(none.newest.is_none() && none.passed_over.is_empty());
        assert_eq!(none.updates(), 0);

        let old = ckpt(&root, 100);
        let mid = ckpt(&root, 200);
        let new = ckpt(&root, 300);
        assert_eq!(
            newest_intact_checkpoint(&root).unwrap().newest,
            Some(new.clone())
        );
        // The newest is damaged: one byte of it changed.
        std::fs::write(new.join("actor.bpk"), [0u8; 64]).unwrap();
        // A half-written one (no marker) is newer still and never considered.
        std::fs::create_dir_all(root.join(CheckpointDir::name(400))).unwrap();
        let found = newest_intact_checkpoint(&root).unwrap();
        assert_eq!(found.newest, Some(mid.clone()));
        assert_eq!(found.updates(), 200);
        assert_eq!(found.passed_over.len(), 1);
        assert_eq!(found.passed_over[0].0, new);
        assert!(matches!(
            found.passed_over[0].1,
            CheckpointError::Damaged { .. }
        ));
        // All damaged: none, each listed newest first.
        std::fs::write(mid.join("actor.bpk"), b"short").unwrap();
        std::fs::remove_file(old.join("actor.bpk")).unwrap();
        let found = newest_intact_checkpoint(&root).unwrap();
        assert!(found.newest.is_none());
        let listed: Vec<&Path> = found.passed_over.iter().map(|(p, _)| p.as_path()).collect();
        assert_eq!(listed, [new.as_path(), mid.as_path(), old.as_path()]);
    }
}
