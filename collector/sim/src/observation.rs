//! What an environment gives out: observations, the outcome of each step, how an episode
//! started, and why one could not.

use serde::Serialize;

use crate::reward::RewardParts;
use crate::world::Pose2;

/// Which step limit applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeMode {
    /// `sim.collect_steps` per episode.
    Collect,
    /// `sim.eval_steps` per episode.
    Eval,
}

/// What the robot senses at a step (images come from the renderer, not here).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Pose (not an input of the policy; for logging and frames).
    pub pose: Pose2,
    /// LiDAR points, agent frame.
    pub lidar: Vec<[f32; 3]>,
    /// The previous action (zero at the start).
    pub prev_action: [f32; 2],
    /// Whether the previous action collided.
    pub collided: bool,
    /// Goal class.
    pub goal_class: u32,
    /// Geodesic distance to the goal's success region, metres.
    pub distance: f32,
}

impl Observation {
    /// Smallest LiDAR range within ±15° of the heading.
    pub fn front_clearance(&self) -> f32 {
        self.lidar
            .iter()
            .filter(|p| p[1].atan2(p[0]).abs() <= 15f32.to_radians())
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .fold(f32::INFINITY, f32::min)
    }
}

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepInfo {
    /// Index of the step (0 for the first action of an episode).
    pub step: u32,
    /// Pose after the step.
    pub pose: Pose2,
    /// The action applied (clipped to the limits).
    pub action: [f32; 2],
    /// Reward.
    pub reward: f32,
    /// Its terms.
    pub reward_parts: RewardParts,
    /// Whether the motion was blocked.
    pub collision: bool,
    /// Geodesic distance to the goal after the step.
    pub distance: f32,
    /// Whether the goal was reached (the episode ends).
    pub success: bool,
    /// Whether the step limit ended the episode.
    pub truncated: bool,
}

impl StepInfo {
    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.success || self.truncated
    }
}

/// What `reset` drew.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpisodeStart {
    /// Home seed.
    pub home: u64,
    /// Floor of that home.
    pub floor: u32,
    /// Goal class.
    pub goal_class: u32,
    /// Start pose.
    pub pose: Pose2,
    /// Geodesic distance from the start to the goal's success region (the shortest path
    /// length of SPL).
    pub start_distance: f32,
}

/// Why an episode could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResetError {
    /// No home tried had a reachable goal at an allowed distance.
    #[error(
        "no start within {min}..={max} m of a reachable goal in {tries} homes drawn from seed {seed}"
    )]
    NoStart {
        /// Seed of the reset.
        seed: u64,
        /// Homes tried.
        tries: usize,
        /// sim.min_start_distance.
        min: f32,
        /// sim.max_start_distance.
        max: f32,
    },
}
