//! One evaluation episode as a report keeps it: where it ran and how it ended, so that
//! intervals can be drawn over homes and floors after the fact.

use serde::{Deserialize, Serialize};

use crate::metrics::EpisodeResult;
use sacnav_sim::spl;

/// The outcome of one episode of an evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// The home's seed.
    pub home: u64,
    /// The floor of the home.
    pub floor: u32,
    /// The goal class's name.
    pub goal_class: String,
    /// Geodesic start distance (m), as the report's distance ranges group it.
    pub start_distance: f32,
    /// Whether it succeeded.
    pub success: bool,
    /// Its SPL.
    pub spl: f32,
}

impl EpisodeOutcome {
    /// The outcome of `result`.
    pub fn of(result: &EpisodeResult) -> Self {
        Self {
            home: result.spec.home,
            floor: result.spec.floor,
            goal_class: sacnav_shared::GOAL_CLASSES
                .get(result.goal_class as usize)
                .map_or_else(
                    || format!("class {}", result.goal_class),
                    |c| (*c).to_string(),
                ),
            start_distance: result.start_distance,
            success: result.success,
            spl: spl(result.success, result.shortest_path, result.path_length),
        }
    }

    /// The floor it ran on, as one key: episodes of one floor share their rooms and goals.
    pub fn floor_key(&self) -> (u64, u32) {
        (self.home, self.floor)
    }
}
