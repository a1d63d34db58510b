//! Evaluation reports made up for the study tables' tests.

use sacnav_eval::{EpisodeOutcome, EvalReport};

/// An episode of home `home`, floor `floor`, goal `class`, `start_distance` metres away,
/// with SPL `spl` (a success when above 0).
pub(crate) fn outcome(
    home: u64,
    floor: u32,
    class: &str,
    start_distance: f32,
    spl: f32,
) -> EpisodeOutcome {
    EpisodeOutcome {
        home,
        floor,
        goal_class: class.into(),
        start_distance,
        success: spl > 0.0,
        spl,
    }
}

/// A report of `policy` (driven by `rater`, for a person's) over `outcomes`, test homes,
/// stuck collisions; only the outcomes are read by the tables.
pub(crate) fn report(
    policy: &str,
    rater: Option<&str>,
    outcomes: Vec<EpisodeOutcome>,
) -> EvalReport {
    let json = serde_json::json!({
        "policy": policy, "rater": rater, "split": "test", "mode": "stuck",
        "episodes": outcomes.len(), "sr": 0.0, "spl": 0.0, "soft_spl": 0.0,
        "collisions_per_episode": 0.0, "by_class": {}, "by_distance": [],
        "outcomes": outcomes
    });
    serde_json::from_value(json).expect("a report")
}
