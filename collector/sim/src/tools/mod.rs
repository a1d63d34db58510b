//! The simulator's inspection commands (`sacnav-sim home|view|rollout`), each with a typed
//! result that the binary prints as JSON.

mod home_summary;
mod rollout;
mod views;

pub use home_summary::{FloorSummary, HomeSummary, home_summary};
pub use rollout::{Rollout, RolloutError, RolloutStep, rollout};
pub use views::{ViewsError, ViewsSummary, write_views};
