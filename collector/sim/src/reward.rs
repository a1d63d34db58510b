//! The reward, term by term: the paper's by default, each weight set in `[sim]`.

use sacnav_shared::SimConfig;
use serde::Serialize;

/// The terms of one step's reward.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RewardParts {
    /// `sim.collision_penalty` (−0.05) when the step collided, else 0.
    pub collision: f32,
    /// `sim.step_penalty` (−0.01).
    pub step: f32,
    /// `sim.progress_weight` (0.1) × (geodesic distance before − after).
    pub progress: f32,
    /// `sim.success_bonus` (1.0) when the step reached the goal, else 0.
    pub success: f32,
}

impl RewardParts {
    /// The terms for a step, with the weights of `sim`.
    pub fn new(
        sim: &SimConfig,
        collided: bool,
        distance_before: f32,
        distance_after: f32,
        success: bool,
    ) -> Self {
        Self {
            collision: if collided { sim.collision_penalty } else { 0.0 },
            step: sim.step_penalty,
            progress: sim.progress_weight * (distance_before - distance_after),
            success: if success { sim.success_bonus } else { 0.0 },
        }
    }

    /// Their sum.
    pub fn total(&self) -> f32 {
        self.collision + self.step + self.progress + self.success
    }
}
