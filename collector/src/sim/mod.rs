//! The robot's world: physics of a differential-drive base among a floor's walls and
//! objects, and its LiDAR.

mod world;

pub use world::{BASE_HEIGHT, LIDAR_FOV, LIDAR_HEIGHT, MoveOutcome, Pose2, World, wrap_angle};
