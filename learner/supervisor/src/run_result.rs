//! A study run's result: its training and the summary of each of its evaluations. Written
//! last, it marks the run finished.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Success rate and SPL of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoreSummary {
    /// Episodes.
    pub episodes: usize,
    /// Success rate.
    pub sr: f64,
    /// Mean SPL.
    pub spl: f64,
}

/// The result of one run of a study (`runs/<name>/result.json` of its results).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The run's folder name, `<arm>-seed<seed>`.
    pub name: String,
    /// Its arm.
    pub arm: String,
    /// Its seed.
    pub seed: u64,
    /// Updates of the checkpoint evaluated.
    pub updates: u64,
    /// Environment steps the replay stored.
    pub env_steps: u64,
    /// Wall time of the training, seconds (on the machine that ran it).
    pub train_seconds: f64,
    /// Steps the learner sampled per step stored, over the run (the replay ratio it held).
    pub sampled_per_stored: Option<f64>,
    /// The checkpoint evaluated (its folder name).
    pub checkpoint: String,
    /// Each evaluation by collision mode.
    pub evals: BTreeMap<String, ScoreSummary>,
    /// When it finished, seconds since the Unix epoch.
    pub finished_unix_s: f64,
}

impl RunResult {
    /// The result at `path`, if there is a readable one.
    pub fn read(path: &Path) -> Option<Self> {
        serde_json::from_slice(&std::fs::read(path).ok()?).ok()
    }
}
