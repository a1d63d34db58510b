//! Where a session's episode stands, as the page reads it.

use serde::{Deserialize, Serialize};

/// Who acts in a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SessionMode {
    /// A policy acts; the page steps it and shows every panel.
    Watch,
    /// A person drives with `W`, `A`, `D` on the camera view alone.
    Play,
}

/// How the episode stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// It goes on.
    Running,
    /// The goal was reached (in its success region and in view).
    Success,
    /// The step limit came first.
    Failure,
}

/// One session's episode after its last step (or at its start): what the page shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeState {
    /// The session.
    pub session: u64,
    /// Watch or play.
    pub mode: SessionMode,
    /// The policy: a baseline's name, `checkpoint:PATH`, or `human`.
    pub policy: String,
    /// The person driving (play only).
    pub rater: Option<String>,
    /// The episode's index in the split's episode set.
    pub episode: usize,
    /// Its home seed.
    pub home: u64,
    /// Its floor.
    pub floor: u32,
    /// The goal's class (what to find).
    pub goal: String,
    /// Steps taken.
    pub step: u32,
    /// The step limit.
    pub step_limit: u32,
    /// The last step's reward (0 before the first).
    pub reward: f32,
    /// The sum of the rewards so far.
    pub episode_return: f32,
    /// Geodesic metres left to the goal's success region; hidden from a person while they
    /// drive (the paper's raters saw the camera view alone).
    pub distance: Option<f32>,
    /// Steps whose motion was blocked.
    pub collisions: u32,
    /// Running, success or failure.
    pub outcome: Outcome,
    /// SPL, once over.
    pub spl: Option<f64>,
    /// Soft SPL, once over.
    pub soft_spl: Option<f64>,
    /// Where a person's finished episode was saved: the rater's report (play only).
    pub saved: Option<String>,
    /// The current frame's address (it changes with every step).
    pub frame: String,
}
