//! The sacnav simulator: seeded, generated multi-room homes ([`home`]), a differential-drive
//! robot among their walls and objects in rapier3d with its LiDAR ([`World`]), a headless wgpu
//! camera ([`render`]), and the navigation environment built on them ([`Env`]: episodes,
//! the paper's reward and success, and the one writer of a step's frame).
//!
//! ```
//! use sacnav_shared::Config;
//! use sacnav_sim::{Env, EpisodeMode, Policy, RandomPolicy};
//!
//! let config = Config::load(None).unwrap();
//! let mut env = Env::new(&config, EpisodeMode::Collect);
//! let start = env.reset(11).unwrap();
//! assert!(start.start_distance > 0.0);
//! let mut policy = RandomPolicy::new(11, &config.sim);
//! let obs = env.observation().unwrap();
//! let info = env.step(policy.act(obs)).unwrap();
//! assert!(info.reward.is_finite());
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod env;
mod episode_seed;
mod episode_set;
pub mod home;
mod observation;
mod policy;
pub mod render;
mod reward;
mod spl;
pub mod tools;
mod world;

pub use env::Env;
pub use episode_seed::episode_seed;
pub use episode_set::{EpisodeSpec, episode_set};
pub use observation::{EpisodeMode, EpisodeStart, Observation, ResetError, StepInfo};
pub use policy::{Policy, RandomPolicy, RoombaPolicy};
pub use reward::RewardParts;
pub use spl::spl;
pub use world::{
    BASE_HEIGHT, CAMERA_FOV, CAMERA_HEIGHT, LIDAR_FOV, LIDAR_HEIGHT, MoveOutcome, Pose2, World,
    wrap_angle,
};
