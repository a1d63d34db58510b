//! Checkpoint directories: written whole under a temporary name, marked complete with the
//! checksum of every file, then renamed into place, so a reader never sees a half-written one
//! and refuses a damaged one.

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

    /// The marker written last: a checkpoint without it is incomplete. Its first line is the
    /// checkpoint's name; each further line is `<XXH3-64 as 16 hex digits>  <file name>`, one
    /// for every other file of the checkpoint.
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

    /// Checks the checkpoint against its marker: every file it lists is there with the
    /// checksum it lists, and no file is missing from it. A truncated, changed or missing file,
    /// or a marker that lists no file, is refused as [`CheckpointError::Damaged`] naming it.
    pub fn verify(&self) -> Result<(), CheckpointError> {
        let marker = self.complete_marker();
        let damaged = |path: &Path, reason: String| CheckpointError::Damaged {
            path: path.to_path_buf(),
            reason,
        };
        let text = std::fs::read(&marker).map_err(io(&marker))?;
        let text = String::from_utf8(text)
            .map_err(|_| damaged(&marker, "the completion marker is not text".into()))?;
        let mut lines = text.lines();
        lines.next();
        let mut listed = Vec::new();
        for line in lines {
            let (sum, name) = line
                .split_once("  ")
                .and_then(|(sum, name)| Some((u64::from_str_radix(sum, 16).ok()?, name)))
                .filter(|(_, name)| !name.is_empty() && !name.contains('/'))
                .ok_or_else(|| damaged(&marker, format!("unreadable line {line:?}")))?;
            let path = self.root.join(name);
            let bytes = std::fs::read(&path).map_err(|e| damaged(&path, e.to_string()))?;
            let found = xxhash_rust::xxh3::xxh3_64(&bytes);
            if found != sum {
                return Err(damaged(
                    &path,
                    format!(
                        "checksum {found:016x} of its {} bytes, the marker says {sum:016x}",
                        bytes.len()
                    ),
                ));
            }
            listed.push(name.to_string());
        }
        if listed.is_empty() {
            return Err(damaged(
                &marker,
                "the marker lists no file checksum (written by an older sacnav?)".into(),
            ));
        }
        for entry in std::fs::read_dir(&self.root).map_err(io(&self.root))? {
            let path = entry.map_err(io(&self.root))?.path();
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default();
            if path != marker && !listed.iter().any(|l| l == name) {
                return Err(damaged(&path, "not listed in the completion marker".into()));
            }
        }
        Ok(())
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
    /// A file of the checkpoint is not what its completion marker says: truncated, changed,
    /// missing or extra.
    #[error("damaged checkpoint file {path}: {reason}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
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
/// directory, then every file is synced and its checksum taken, the completion marker (the
/// checksums) written and synced, and the directory renamed to `ckpt-<updates>`; at most `keep`
/// complete checkpoints remain. Returns the checkpoint's directory. When anything fails (a
/// full disk, say), the temporary directory is removed and the checkpoints already in `root`
/// are left as they were.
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
    if let Err(e) = fill(&tmp).and_then(|()| seal(&tmp, &name)) {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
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

/// Syncs every file of the temporary checkpoint `tmp` and writes its completion marker: the
/// name, then the checksum of each file.
fn seal(tmp: &Path, name: &str) -> Result<(), CheckpointError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(tmp).map_err(io(tmp))? {
        files.push(entry.map_err(io(tmp))?.path());
    }
    files.sort();
    let mut marker_text = format!("{name}\n");
    for path in &files {
        let bytes = std::fs::read(path).map_err(io(path))?;
        File::open(path)
            .and_then(|f| f.sync_all())
            .map_err(io(path))?;
        let file_name =
            path.file_name()
                .and_then(|n| n.to_str())
                .ok_or_else(|| CheckpointError::State {
                    path: path.clone(),
                    message: "a checkpoint file name must be UTF-8".into(),
                })?;
        marker_text.push_str(&format!(
            "{:016x}  {file_name}\n",
            xxhash_rust::xxh3::xxh3_64(&bytes)
        ));
    }
    let marker = CheckpointDir::new(tmp).complete_marker();
    let mut f = File::create(&marker).map_err(io(&marker))?;
    f.write_all(marker_text.as_bytes()).map_err(io(&marker))?;
    f.sync_all().map_err(io(&marker))
}

/// Copies the complete checkpoint `src` into `root` under its own name, as
/// [`write_checkpoint`] writes (whole under a temporary name, then renamed), keeping `keep`
/// checkpoints there. A damaged `src` is refused ([`CheckpointDir::verify`]), so a copy is
/// never sealed over bad bytes. Returns the copy.
pub fn copy_checkpoint(src: &Path, root: &Path, keep: usize) -> Result<PathBuf, CheckpointError> {
    let from = CheckpointDir::new(src);
    let updates = from
        .updates()
        .filter(|_| from.is_complete())
        .ok_or_else(|| CheckpointError::State {
            path: src.to_path_buf(),
            message: "not a complete checkpoint named ckpt-<updates>".into(),
        })?;
    from.verify()?;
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

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), CheckpointError> {
        let path = dir.join(name);
        std::fs::write(&path, bytes).map_err(|source| CheckpointError::Io { path, source })
    }

    /// A checkpoint of two files in a temp dir.
    fn two_files() -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let ckpt = write_checkpoint(dir.path(), 5, 2, |tmp| {
            write(tmp, "critic.bpk", &[7u8; 1000])?;
            write(tmp, "sac.json", b"{\"updates\":5}")
        })
        .unwrap();
        (dir, ckpt)
    }

    #[test]
    fn a_written_checkpoint_verifies_and_every_kind_of_damage_is_named() {
        let (_dir, ckpt) = two_files();
        let c = CheckpointDir::new(&ckpt);
        c.verify().unwrap();
        let marker = std::fs::read_to_string(c.complete_marker()).unwrap();
        assert!(marker.starts_with("ckpt-000000000005\n"), "{marker}");
        assert_eq!(marker.lines().count(), 3, "{marker}");

        let damaged_file = |e: CheckpointError| match e {
            CheckpointError::Damaged { path, reason } => (path, reason),
            other => panic!("not a damaged checkpoint: {other}"),
        };
        let critic = c.critic();
        let good = std::fs::read(&critic).unwrap();
        let mut flipped = good.clone();
        flipped[500] ^= 0x10;
        std::fs::write(&critic, &flipped).unwrap();
        let (path, reason) = damaged_file(c.verify().unwrap_err());
        assert_eq!(path, critic);
        assert!(reason.contains("checksum"), "{reason}");
        std::fs::write(&critic, &good[..600]).unwrap();
        let (path, reason) = damaged_file(c.verify().unwrap_err());
        assert!(path == critic && reason.contains("600 bytes"), "{reason}");
        std::fs::remove_file(&critic).unwrap();
        assert_eq!(
            damaged_file(c.verify().unwrap_err()).0,
            critic,
            "a missing file"
        );
        std::fs::write(&critic, &good).unwrap();
        c.verify().unwrap();
        std::fs::write(ckpt.join("extra.bpk"), b"?").unwrap();
        assert_eq!(
            damaged_file(c.verify().unwrap_err()).0,
            ckpt.join("extra.bpk")
        );
        std::fs::remove_file(ckpt.join("extra.bpk")).unwrap();
        std::fs::write(c.complete_marker(), "ckpt-000000000005").unwrap();
        let (path, reason) = damaged_file(c.verify().unwrap_err());
        assert!(
            path == c.complete_marker() && reason.contains("no file"),
            "{reason}"
        );
        std::fs::write(c.complete_marker(), "ckpt-000000000005\nzz  critic.bpk\n").unwrap();
        assert!(
            damaged_file(c.verify().unwrap_err())
                .1
                .contains("unreadable line")
        );
        // A damaged checkpoint is not copied (its copy would be sealed over the bad bytes).
        assert!(copy_checkpoint(&ckpt, &ckpt.with_file_name("best"), 1).is_err());
    }

    #[test]
    fn a_checkpoint_that_fails_to_write_leaves_nothing_and_the_older_ones_intact() {
        let (dir, older) = two_files();
        let err = write_checkpoint(dir.path(), 9, 2, |tmp| {
            write(tmp, "critic.bpk", b"part")?;
            Err(CheckpointError::Io {
                path: tmp.join("actor.bpk"),
                source: std::io::Error::from(rustix::io::Errno::NOSPC),
            })
        })
        .unwrap_err();
        assert!(err.to_string().contains("No space left"), "{err}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(
            left,
            std::slice::from_ref(&older),
            "the half-written checkpoint was not removed"
        );
        CheckpointDir::new(&older).verify().unwrap();
        assert_eq!(latest_checkpoint(dir.path()).unwrap(), Some(older));
    }

    #[test]
    fn a_copy_is_a_complete_checkpoint_of_the_same_files() {
        let dir = tempfile::tempdir().unwrap();
        let src = write_checkpoint(&dir.path().join("a"), 7, 2, |tmp| {
            write(tmp, "actor.bpk", b"weights")
        })
        .unwrap();
        let best = dir.path().join("best");
        let copy = copy_checkpoint(&src, &best, 1).unwrap();
        assert_eq!(copy, best.join("ckpt-000000000007"));
        assert!(CheckpointDir::new(&copy).is_complete());
        assert_eq!(std::fs::read(copy.join("actor.bpk")).unwrap(), b"weights");
        // Keeping one: a newer copy replaces it.
        let newer = write_checkpoint(&dir.path().join("a"), 9, 2, |tmp| {
            write(tmp, "actor.bpk", b"w9")
        })
        .unwrap();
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
