//! A picture of one evaluation episode.

use std::path::Path;

use sacnav_sim::home::{EpisodePath, Floor, HomePngError, write_path_png};

use crate::metrics::EpisodeResult;

/// Draws the episode's floor, goal objects, start, path and collisions (see
/// [`write_path_png`]), labelled with its outcome.
pub fn write_episode_png(
    floor: &Floor,
    home: u64,
    result: &EpisodeResult,
    path: &Path,
) -> Result<(), HomePngError> {
    let drawn = EpisodePath {
        goal_class: result.goal_class,
        path: &result.path,
        collided: &result.collided,
        success: result.success,
        steps: result.steps,
    };
    write_path_png(floor, home, &drawn, path)
}
