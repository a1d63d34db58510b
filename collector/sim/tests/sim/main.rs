//! The simulator's tests, one binary: homes, robot physics and LiDAR, the environment, the
//! camera (on a GPU or on Mesa's lavapipe, which `.ci/run` installs) and the `sacnav-sim`
//! commands.

#![allow(clippy::unwrap_used)]

mod canvas;
mod env;
mod home;
mod render;
mod run;
mod shortest_path;
mod world;
