//! Success rate, SPL and soft SPL, overall and by goal class and start distance.

use std::collections::BTreeMap;

use sacnav_shared::GOAL_CLASSES;
use serde::{Deserialize, Serialize};

use crate::episode_outcome::EpisodeOutcome;
use sacnav_sim::{EpisodeSpec, spl};

/// What one evaluation episode did (its path is not kept in JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// The episode.
    pub spec: EpisodeSpec,
    /// Goal class.
    pub goal_class: u32,
    /// Geodesic distance from the start to the success region on the distance field (8-connected
    /// Dijkstra): what starts are drawn by and distance buckets group by.
    pub start_distance: f32,
    /// Length of the any-angle shortest path from the start to the success region: SPL's o_i.
    pub shortest_path: f32,
    /// Geodesic distance left at the end.
    pub final_distance: f32,
    /// Path length driven: l_i.
    pub path_length: f32,
    /// Whether it succeeded: S_i.
    pub success: bool,
    /// Steps taken.
    pub steps: u32,
    /// Steps whose motion was blocked.
    pub collisions: u32,
    /// Poses (x, y) at every step, start included.
    #[serde(skip, default)]
    pub path: Vec<[f32; 2]>,
    /// Whether each step collided.
    #[serde(skip, default)]
    pub collided: Vec<bool>,
}

/// Soft SPL of one episode: (1 − d_T / o) · o / max(l, o), clamped at 0.
pub fn soft_spl(shortest: f32, final_distance: f32, path: f32) -> f32 {
    if shortest <= 0.0 {
        return 1.0;
    }
    let progress = (1.0 - final_distance / shortest).max(0.0);
    progress * shortest / path.max(shortest)
}

/// Aggregates of a group of episodes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// Episodes.
    pub episodes: usize,
    /// Success rate.
    pub sr: f64,
    /// Mean SPL.
    pub spl: f64,
}

fn group<'a>(results: impl Iterator<Item = &'a EpisodeResult>) -> Group {
    let (mut n, mut s, mut p) = (0usize, 0.0f64, 0.0f64);
    for r in results {
        n += 1;
        s += f64::from(u8::from(r.success));
        p += f64::from(spl(r.success, r.shortest_path, r.path_length));
    }
    if n == 0 {
        Group::default()
    } else {
        Group {
            episodes: n,
            sr: s / n as f64,
            spl: p / n as f64,
        }
    }
}

/// The episodes of one start-distance range.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DistanceGroup {
    /// The range in metres: "0-5", "5-10" or "10-15" (the last one open above).
    pub range: String,
    /// Its episodes' aggregates.
    #[serde(flatten)]
    pub group: Group,
}

/// The report of an evaluation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Policy name.
    pub policy: String,
    /// Who drove, for a person's episodes (policy `human`, from `sacnav-viewer`); absent for
    /// a program's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rater: Option<String>,
    /// Split name.
    pub split: String,
    /// Collision mode.
    pub mode: String,
    /// Episodes.
    pub episodes: usize,
    /// Success rate.
    pub sr: f64,
    /// Mean SPL.
    pub spl: f64,
    /// The shortest path SPL divides by: [`SPL_SHORTEST_PATH`] for reports made now; reports
    /// written before it was named divided by the 8-connected grid's geodesic.
    #[serde(default = "grid_shortest_path")]
    pub spl_shortest_path: String,
    /// Mean soft SPL (on the distance field's geodesic: progress and the path's denominator).
    pub soft_spl: f64,
    /// Mean collisions per episode.
    pub collisions_per_episode: f64,
    /// By goal class.
    pub by_class: BTreeMap<String, Group>,
    /// By start distance, nearest range first: "0-5", "5-10", "10-15" metres.
    pub by_distance: Vec<DistanceGroup>,
    /// Every episode's outcome, in episode order (empty in reports written before they were
    /// kept).
    #[serde(default)]
    pub outcomes: Vec<EpisodeOutcome>,
}

/// What SPL divides by: the any-angle shortest path (Lazy Theta* over the navigation grid,
/// pulled taut; `sacnav_sim::home::ShortestPath`).
pub const SPL_SHORTEST_PATH: &str = "any-angle";

fn grid_shortest_path() -> String {
    "8-connected grid".into()
}

/// Start-distance buckets.
const BUCKETS: [(&str, f32, f32); 3] = [
    ("0-5", 0.0, 5.0),
    ("5-10", 5.0, 10.0),
    ("10-15", 10.0, f32::INFINITY),
];

impl EvalReport {
    /// Summarises `results`.
    pub fn new(policy: &str, split: &str, mode: &str, results: &[EpisodeResult]) -> Self {
        let all = group(results.iter());
        let n = results.len().max(1) as f64;
        let mut by_class = BTreeMap::new();
        for (c, name) in GOAL_CLASSES.iter().enumerate() {
            let g = group(results.iter().filter(|r| r.goal_class as usize == c));
            if g.episodes > 0 {
                by_class.insert((*name).to_string(), g);
            }
        }
        let by_distance = BUCKETS
            .iter()
            .map(|&(name, lo, hi)| DistanceGroup {
                range: name.to_string(),
                group: group(
                    results
                        .iter()
                        .filter(|r| r.start_distance >= lo && r.start_distance < hi),
                ),
            })
            .collect();
        Self {
            policy: policy.to_string(),
            rater: None,
            split: split.to_string(),
            mode: mode.to_string(),
            episodes: results.len(),
            sr: all.sr,
            spl: all.spl,
            spl_shortest_path: SPL_SHORTEST_PATH.into(),
            soft_spl: results
                .iter()
                .map(|r| f64::from(soft_spl(r.start_distance, r.final_distance, r.path_length)))
                .sum::<f64>()
                / n,
            collisions_per_episode: results.iter().map(|r| f64::from(r.collisions)).sum::<f64>()
                / n,
            by_class,
            by_distance,
            outcomes: results.iter().map(EpisodeOutcome::of).collect(),
        }
    }

    /// The start-distance range (its name) that `distance` metres fall in.
    pub fn distance_range(distance: f32) -> &'static str {
        BUCKETS
            .iter()
            .find(|&&(_, lo, hi)| distance >= lo && distance < hi)
            .map_or(BUCKETS[0].0, |&(name, _, _)| name)
    }

    /// The start-distance ranges' names, nearest first.
    pub fn distance_ranges() -> [&'static str; 3] {
        BUCKETS.map(|(name, _, _)| name)
    }

    /// The header of a summary table, one row per report (see [`EvalReport::summary_row`]).
    pub const SUMMARY_HEADER: &'static str = "| policy | split | mode | episodes | SR | SPL | soft SPL | collisions/episode |\n|---|---|---|---|---|---|---|---|\n";

    /// This report's row of a summary table.
    pub fn summary_row(&self) -> String {
        format!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.2} |\n",
            self.policy,
            self.split,
            self.mode,
            self.episodes,
            self.sr,
            self.spl,
            self.soft_spl,
            self.collisions_per_episode
        )
    }

    /// The tables by goal class and by start distance.
    pub fn breakdown_markdown(&self) -> String {
        let mut t = String::from("| by goal class | episodes | SR | SPL |\n|---|---|---|---|\n");
        for (k, g) in &self.by_class {
            t.push_str(&format!(
                "| {k} | {} | {:.3} | {:.3} |\n",
                g.episodes, g.sr, g.spl
            ));
        }
        t.push_str("\n| by start distance (m) | episodes | SR | SPL |\n|---|---|---|---|\n");
        for d in &self.by_distance {
            let g = &d.group;
            t.push_str(&format!(
                "| {} | {} | {:.3} | {:.3} |\n",
                d.range, g.episodes, g.sr, g.spl
            ));
        }
        t
    }

    /// The report as Markdown: its summary row, then the tables by goal class and distance.
    pub fn markdown(&self) -> String {
        format!(
            "{}{}\n{}",
            Self::SUMMARY_HEADER,
            self.summary_row(),
            self.breakdown_markdown()
        )
    }
}
