//! The paper's reward, term by term.

use serde::Serialize;

/// Penalty for a step whose motion was blocked.
pub const COLLISION_PENALTY: f32 = -0.05;
/// Penalty for every step.
pub const STEP_PENALTY: f32 = -0.01;
/// Weight of the progress term: `0.1 × (d(s) − d(s'))`.
pub const PROGRESS_WEIGHT: f32 = 0.1;
/// Bonus for reaching the goal.
pub const SUCCESS_BONUS: f32 = 1.0;

/// The terms of one step's reward.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RewardParts {
    /// −0.05 when the step collided, else 0.
    pub collision: f32,
    /// −0.01.
    pub step: f32,
    /// 0.1 × (geodesic distance before − after).
    pub progress: f32,
    /// 1.0 when the step reached the goal, else 0.
    pub success: f32,
}

impl RewardParts {
    /// The terms for a step.
    pub fn new(collided: bool, distance_before: f32, distance_after: f32, success: bool) -> Self {
        Self {
            collision: if collided { COLLISION_PENALTY } else { 0.0 },
            step: STEP_PENALTY,
            progress: PROGRESS_WEIGHT * (distance_before - distance_after),
            success: if success { SUCCESS_BONUS } else { 0.0 },
        }
    }

    /// Their sum.
    pub fn total(&self) -> f32 {
        self.collision + self.step + self.progress + self.success
    }
}
