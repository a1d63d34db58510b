//! What the learner records each time it starts (`learner/starts.jsonl`): fresh or resumed,
//! and from how many updates. The soak reads it to check that every learner kill is followed by
//! a resume from at least as far as the one before.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// One line of `learner/starts.jsonl`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LearnerStart {
    /// The learner's process id.
    pub pid: u32,
    /// Updates it starts from: the checkpoint's, or 0 when it starts fresh.
    pub updates: u64,
    /// Steps sampled before this start (the checkpoint's count).
    pub sampled_steps: u64,
    /// The checkpoint it resumed from; `None` when it started fresh.
    pub resumed_from: Option<PathBuf>,
}

impl LearnerStart {
    /// Appends this start to `path` as one JSON line, written with one `write` and synced.
    ///
    /// # Errors
    /// The I/O error of opening, writing or syncing `path`.
    pub fn append_to(&self, path: &Path) -> std::io::Result<()> {
        let mut line = serde_json::to_vec(self).map_err(std::io::Error::other)?;
        line.push(b'\n');
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?;
        file.write_all(&line)?;
        file.sync_data()
    }

    /// Every start recorded in `path`, oldest first; a missing file holds none, and a line a
    /// killed writer left unfinished (the last one, without its newline) is passed over.
    ///
    /// # Errors
    /// The I/O error of reading `path`, or a complete line that is not a start record.
    pub fn read_all(path: &Path) -> std::io::Result<Vec<Self>> {
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(e),
        };
        let complete = text.rfind('\n').map_or("", |end| &text[..end]);
        complete
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                serde_json::from_str(l).map_err(|e| {
                    std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!("{}: {e} in {l:?}", path.display()),
                    )
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_read_back_as_written_and_an_unfinished_line_is_passed_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("starts.jsonl");
        assert!(LearnerStart::read_all(&path).unwrap().is_empty());
        let fresh = LearnerStart {
            pid: 7,
            updates: 0,
            sampled_steps: 0,
            resumed_from: None,
        };
        let resumed = LearnerStart {
            pid: 9,
            updates: 500,
            sampled_steps: 320_000,
            resumed_from: Some(dir.path().join("ckpt-000000000500")),
        };
        fresh.append_to(&path).unwrap();
        resumed.append_to(&path).unwrap();
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        file.write_all(b"{\"pid\":11,\"upd").unwrap();
        assert_eq!(LearnerStart::read_all(&path).unwrap(), [fresh, resumed]);
        std::fs::write(&path, "not json\n").unwrap();
        assert!(LearnerStart::read_all(&path).is_err());
    }
}
