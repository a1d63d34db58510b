//! `sacnav-sim rollout`: one seeded episode of a scripted policy, step by step.

use sacnav_shared::{Config, GOAL_CLASSES};
use serde::Serialize;

use crate::env::Env;
use crate::observation::{EpisodeMode, ResetError};
use crate::policy::Policy;
use crate::reward::RewardParts;

/// Why a rollout could not run.
#[derive(Debug, thiserror::Error)]
pub enum RolloutError {
    /// No episode could start from the seed.
    #[error(transparent)]
    Reset(#[from] ResetError),
}

/// One step of a [`Rollout`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RolloutStep {
    /// Pose after the step: x, y (m), yaw (rad).
    pub pose: [f32; 3],
    /// The action taken: linear (m/s), angular (rad/s).
    pub action: [f32; 2],
    /// Reward.
    pub reward: f32,
    /// Its terms.
    pub reward_parts: RewardParts,
    /// Whether the motion was blocked.
    pub collision: bool,
    /// Geodesic distance to the goal's success region after the step.
    pub distance: f32,
    /// Whether the episode succeeded with this step.
    pub success: bool,
}

/// One seeded episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rollout {
    /// The episode seed.
    pub seed: u64,
    /// Home seed.
    pub home: u64,
    /// Floor index.
    pub floor: u32,
    /// Goal class name.
    pub goal_class: &'static str,
    /// Geodesic start distance to the success region.
    pub start_distance: f32,
    /// Start pose: x, y, yaw.
    pub start_pose: [f32; 3],
    /// The steps.
    pub steps: Vec<RolloutStep>,
}

/// Runs episode `seed` (evaluation mode) for at most `steps` steps with `policy`.
pub fn rollout(
    config: &Config,
    seed: u64,
    steps: u32,
    policy: &mut dyn Policy,
) -> Result<Rollout, RolloutError> {
    let mut env = Env::new(config, EpisodeMode::Eval);
    let start = env.reset(seed)?;
    let mut trajectory = Vec::new();
    for _ in 0..steps {
        let Some(obs) = env.observation() else { break };
        let action = policy.act(obs);
        let Some(info) = env.step(action) else { break };
        trajectory.push(RolloutStep {
            pose: [info.pose.x, info.pose.y, info.pose.yaw],
            action: info.action,
            reward: info.reward,
            reward_parts: info.reward_parts,
            collision: info.collision,
            distance: info.distance,
            success: info.success,
        });
        if info.done() {
            break;
        }
    }
    Ok(Rollout {
        seed,
        home: start.home,
        floor: start.floor,
        goal_class: GOAL_CLASSES[start.goal_class as usize],
        start_distance: start.start_distance,
        start_pose: [start.pose.x, start.pose.y, start.pose.yaw],
        steps: trajectory,
    })
}
