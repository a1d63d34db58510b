//! The `[sim]` table: the robot, its limits and how episodes run.

use serde::{Deserialize, Serialize};

use crate::action_bound::ActionBound;
use crate::config_error::ConfigError;

/// What happens when the robot drives into an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CollisionMode {
    /// Motion into the obstacle stops at contact (the realistic behaviour).
    Stuck,
    /// The robot slides along the obstacle (as in Habitat).
    Slide,
}

impl CollisionMode {
    /// Its name in the config and in reports: `stuck` or `slide`.
    pub fn name(self) -> &'static str {
        match self {
            CollisionMode::Stuck => "stuck",
            CollisionMode::Slide => "slide",
        }
    }
}

/// The `[sim]` table. Defaults are LoCoBot-like; [`SimConfig::check`] holds each field's range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Collision behaviour (default "stuck").
    pub collision: CollisionMode,
    /// Seconds per action (default 0.25).
    pub control_period_s: f32,
    /// Fastest forward speed, m/s (default 0.5).
    pub max_linear: f32,
    /// Fastest backward speed, m/s, as a positive number (default 0.1).
    pub max_reverse: f32,
    /// Fastest turn, rad/s (default 1.5).
    pub max_angular: f32,
    /// LiDAR range, metres (default 8.0): rays that hit nothing report the point at this range.
    pub lidar_range: f32,
    /// Step limit of an episode while collecting (default 100).
    pub collect_steps: u32,
    /// Step limit of an episode while evaluating (default 500).
    pub eval_steps: u32,
    /// Nearest a start may be to the goal's success region, geodesic metres (default 1.0).
    pub min_start_distance: f32,
    /// Farthest a start may be from it (default 15.0).
    pub max_start_distance: f32,
    /// Reward per metre of geodesic progress towards the goal (default 0.1, the paper's).
    pub progress_weight: f32,
    /// Reward of a step whose motion was blocked (default −0.05).
    pub collision_penalty: f32,
    /// Reward of every step (default −0.01).
    pub step_penalty: f32,
    /// Reward of the step that reaches the goal (default 1.0).
    pub success_bonus: f32,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            collision: CollisionMode::Stuck,
            control_period_s: 0.25,
            max_linear: 0.5,
            max_reverse: 0.1,
            max_angular: 1.5,
            lidar_range: 8.0,
            collect_steps: 100,
            eval_steps: 500,
            min_start_distance: 1.0,
            max_start_distance: 15.0,
            progress_weight: 0.1,
            collision_penalty: -0.05,
            step_penalty: -0.01,
            success_bonus: 1.0,
        }
    }
}

impl SimConfig {
    /// The ranges of the two action components, linear `[−max_reverse, max_linear]` m/s and
    /// angular `[−max_angular, max_angular]` rad/s: what a policy's [−1, 1]² maps onto.
    pub fn action_bounds(&self) -> [ActionBound; 2] {
        [
            ActionBound::new(-self.max_reverse, self.max_linear),
            ActionBound::symmetric(self.max_angular),
        ]
    }

    /// Checks every field against its range; the error names the first that is out of it.
    pub fn check(&self) -> Result<(), ConfigError> {
        let r = self;
        let check = |field: &'static str, v: f32, lo: f32, hi: f32| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(v)
            } else {
                Err(ConfigError::Field {
                    field,
                    value: v.to_string(),
                    reason: format!("must be within {lo}..={hi}"),
                })
            }
        };
        let steps = |field: &'static str, v: u32| {
            if (1..=100_000).contains(&v) {
                Ok(v)
            } else {
                Err(ConfigError::Field {
                    field,
                    value: v.to_string(),
                    reason: "must be within 1..=100000".into(),
                })
            }
        };
        check("sim.control_period_s", r.control_period_s, 0.01, 2.0)?;
        check("sim.max_linear", r.max_linear, 0.0, 3.0)?;
        check("sim.max_reverse", r.max_reverse, 0.0, 3.0)?;
        check("sim.max_angular", r.max_angular, 0.0, 10.0)?;
        check("sim.lidar_range", r.lidar_range, 0.5, 100.0)?;
        steps("sim.collect_steps", r.collect_steps)?;
        steps("sim.eval_steps", r.eval_steps)?;
        check(
            "sim.min_start_distance",
            r.min_start_distance,
            0.0,
            r.max_start_distance,
        )?;
        check("sim.max_start_distance", r.max_start_distance, 0.5, 100.0)?;
        check("sim.progress_weight", r.progress_weight, 0.0, 100.0)?;
        check("sim.collision_penalty", r.collision_penalty, -100.0, 0.0)?;
        check("sim.step_penalty", r.step_penalty, -10.0, 0.0)?;
        check("sim.success_bonus", r.success_bonus, 0.0, 1000.0)?;
        Ok(())
    }
}
