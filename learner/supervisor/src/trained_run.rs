//! The record of a study run's finished training, kept in its run directory.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// What a study run's training ended with: written once the learner has spent the budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainedRun {
    /// The final checkpoint (a folder of the run's `learner/checkpoints`).
    pub checkpoint: PathBuf,
    /// Its update count.
    pub updates: u64,
    /// Environment steps the replay stored.
    pub env_steps: u64,
    /// Wall time of the training, seconds.
    pub seconds: f64,
    /// Times the learner was restarted during it.
    pub restarts: u64,
    /// Steps the learner sampled per step the replay stored, over the whole run (the
    /// learner's last metrics line; `None` without one).
    pub sampled_per_stored: Option<f64>,
}

impl TrainedRun {
    /// The record at `path`, if there is a readable one.
    pub fn read(path: &Path) -> Option<Self> {
        serde_json::from_slice(&std::fs::read(path).ok()?).ok()
    }
}
