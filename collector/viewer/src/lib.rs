//! The sacnav viewer: a page in the browser, served on 127.0.0.1, to watch a policy drive an
//! episode step by step with every panel of the episode videos (camera, goal mask, LiDAR,
//! map), and to drive episodes yourself as the paper's human raters did: `W`, `A`, `D` on
//! the camera view alone, one episode a home, the policies' starts and step limit. A
//! person's episodes are scored by the rule and metrics of every policy and kept in the run
//! ([`HumanLog`]: `report/human/<split>-<mode>/<rater>.json`, `sacnav-eval --json`'s schema
//! with the policy `human`).
//!
//! ```no_run
//! use std::sync::Arc;
//! use sacnav_shared::{Config, RunDir};
//! use sacnav_viewer::{Viewer, ViewerOptions, serve};
//!
//! # async fn run() -> anyhow::Result<()> {
//! let run = RunDir::new("runs/easy");
//! let config = Config::load(run.config_or(None).as_deref())?;
//! let viewer = Arc::new(Viewer::new(run, config, ViewerOptions::default())?);
//! let listener = tokio::net::TcpListener::bind(("127.0.0.1", 8765)).await?;
//! serve(listener, viewer, async { let _ = tokio::signal::ctrl_c().await; }).await?;
//! # Ok(())
//! # }
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod allowed_hosts;
mod api_error;
mod episode_state;
mod frame_png;
mod human_log;
mod key;
mod key_rate;
mod routes;
mod session;
mod viewer;
mod viewer_options;

pub use allowed_hosts::{AllowedHosts, check_host};
pub use api_error::ApiError;
pub use episode_state::{EpisodeState, Outcome, SessionMode};
pub use frame_png::encode_png;
pub use human_log::{HUMAN_POLICY, HumanEpisode, HumanLog, HumanLogError};
pub use key::Key;
pub use key_rate::KeyRate;
pub use routes::{KeyRequest, PAGE, PlayRequest, WatchRequest, router, serve};
pub use session::{PLAY_VIEW_SIDE, SessionPolicy};
pub use viewer::{RATER_NAME_MAX, RaterEpisode, RaterInfo, RunInfo, Viewer, ViewerError};
pub use viewer_options::ViewerOptions;
