//! The last step of a collector's stream that the store holds: what a resent frame is
//! compared with, so that the replay stores each step at most once.

use serde::{Deserialize, Serialize};

/// A collector's place in its stream: an episode and a step of it, and whether that step
/// ended the episode. A collector's frames come in order of (episode, step): its episode ids
/// only grow (by one an episode, and past every earlier one when the collector starts
/// again), and its steps count up from 0 within each episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepMark {
    /// Episode id.
    pub episode: u64,
    /// Step within the episode.
    pub step: u32,
    /// The step ended its episode (terminal or truncated).
    pub ended: bool,
}

impl StepMark {
    /// Whether the step `(episode, step)` comes at or before this mark in the stream: a
    /// frame of it was stored already.
    pub fn covers(&self, episode: u64, step: u32) -> bool {
        (episode, step) <= (self.episode, self.step)
    }

    /// The later of two marks of one stream.
    pub fn max(self, other: StepMark) -> StepMark {
        if (other.episode, other.step) > (self.episode, self.step) {
            other
        } else {
            self
        }
    }
}
