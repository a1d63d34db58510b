//! The robot's world: physics of a differential-drive base among a floor's walls and
//! objects, its LiDAR, and the navigation environment built on them.

mod env;
mod policy;
mod reward;
mod world;

pub use env::{Env, EpisodeMode, EpisodeStart, Observation, ResetError, StepInfo};
pub use policy::{Policy, RandomPolicy, RoombaPolicy};
pub use reward::{COLLISION_PENALTY, PROGRESS_WEIGHT, RewardParts, STEP_PENALTY, SUCCESS_BONUS};
pub use world::{
    BASE_HEIGHT, CAMERA_FOV, CAMERA_HEIGHT, LIDAR_FOV, LIDAR_HEIGHT, MoveOutcome, Pose2, World,
    wrap_angle,
};
