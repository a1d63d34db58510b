//! A training run's progress, sampled while it trains: the collectors' recent episodes (from
//! the replay's status) and the learner's update count (from its metrics).

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use sacnav_shared::{RunDir, now_unix_s};
use serde::{Deserialize, Serialize};

/// One sample of a run's progress: a line of `report/progress.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProgressSample {
    /// When it was taken, seconds since the Unix epoch.
    pub unix_s: f64,
    /// Frames (environment steps) the replay has stored.
    pub frames: u64,
    /// Collection episodes seen to their end.
    pub episodes: u64,
    /// Success rate of the collectors' last 100 episodes.
    pub recent_success_rate: f64,
    /// Mean return of those episodes.
    pub recent_mean_return: f64,
    /// Learner updates (0 before its first metrics line).
    pub updates: u64,
}

/// Why a sample could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum ProgressError {
    /// A file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file is not what the replay or the learner writes.
    #[error("{path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

/// The fields of the replay's status a sample takes.
#[derive(Deserialize)]
struct ReplayStatusView {
    frames: u64,
    episodes: u64,
    recent_success_rate: f64,
    recent_mean_return: f64,
}

/// The field of a learner metrics line a sample takes.
#[derive(Deserialize)]
struct LearnerMetricsView {
    updates: u64,
}

/// When a run's report starts its wall-time axis: the earliest of its progress samples and
/// held-out evaluations (`times`), seconds since the Unix epoch; 0 for none.
pub fn run_start_unix_s(times: impl IntoIterator<Item = f64>) -> f64 {
    let t0 = times.into_iter().fold(f64::INFINITY, f64::min);
    if t0.is_finite() { t0 } else { 0.0 }
}

impl ProgressSample {
    /// This sample as TensorBoard scalars (`collectors/<field>`), logged at the learner's
    /// update count, the step of every other scalar of a run.
    pub fn scalars(&self) -> [(&'static str, f64); 4] {
        [
            ("collectors/recent_success_rate", self.recent_success_rate),
            ("collectors/recent_mean_return", self.recent_mean_return),
            ("collectors/episodes", self.episodes as f64),
            ("collectors/frames", self.frames as f64),
        ]
    }

    /// Takes a sample of the run in `run` now. The replay's status file must exist; a
    /// learner that has not written metrics yet counts 0 updates.
    pub fn take(run: &RunDir) -> Result<Self, ProgressError> {
        let path = run.status_json();
        let text = std::fs::read_to_string(&path).map_err(|source| ProgressError::Io {
            path: path.clone(),
            source,
        })?;
        let status: ReplayStatusView =
            serde_json::from_str(&text).map_err(|source| ProgressError::Parse { path, source })?;
        let metrics = run.metrics_file();
        let updates = match last_line(&metrics)? {
            Some(line) => {
                serde_json::from_str::<LearnerMetricsView>(&line)
                    .map_err(|source| ProgressError::Parse {
                        path: metrics,
                        source,
                    })?
                    .updates
            }
            None => 0,
        };
        Ok(Self {
            unix_s: now_unix_s(),
            frames: status.frames,
            episodes: status.episodes,
            recent_success_rate: status.recent_success_rate,
            recent_mean_return: status.recent_mean_return,
            updates,
        })
    }
}

/// The last complete line of `path` (none if the file is missing or has none), read from the
/// file's end so a long metrics file costs no more than a short one.
fn last_line(path: &Path) -> Result<Option<String>, ProgressError> {
    const TAIL: u64 = 64 * 1024;
    let io = |source| ProgressError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(e)),
    };
    let len = file.metadata().map_err(io)?.len();
    file.seek(SeekFrom::Start(len.saturating_sub(TAIL)))
        .map_err(io)?;
    let mut tail = Vec::new();
    file.read_to_end(&mut tail).map_err(io)?;
    let text = String::from_utf8_lossy(&tail);
    let Some(end) = text.rfind('\n') else {
        return Ok(None);
    };
    let complete = &text[..end];
    let line = complete.rsplit('\n').next().unwrap_or(complete).trim();
    Ok((!line.is_empty()).then(|| line.to_string()))
}
