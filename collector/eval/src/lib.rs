//! The sacnav evaluation suite: fixed, seeded episode sets on held-out homes
//! ([`episode_set`]), run in parallel and deterministically ([`run_eval`],
//! [`run_eval_learned`]) with the paper's scripted baselines (random, Roomba, topological
//! graph traversal), a geodesic oracle or a learner checkpoint's actor, scored by success
//! rate, SPL and soft SPL by goal class and start distance ([`EvalReport`]), with pictures of
//! what the robot did ([`write_episode_pages`]).
//!
//! ```no_run
//! use sacnav_eval::{EvalPolicyName, EvalReport, episode_set, run_eval};
//! use sacnav_shared::Config;
//! use sacnav_sim::home::Split;
//!
//! let config = Config::load(None).unwrap();
//! let specs = episode_set(Split::Test, 2, &config.home);
//! let results = run_eval(&config, EvalPolicyName::Roomba, &specs, 2).unwrap();
//! println!("{}", EvalReport::new("roomba", "test", "stuck", &results).markdown());
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod episode_pages;
mod episode_png;
mod episode_set;
mod eval_policy;
mod metrics;
mod runner;

pub use episode_pages::{EpisodePagesError, write_episode_pages};
pub use episode_png::write_episode_png;
pub use episode_set::{EpisodeSpec, episode_set};
pub use eval_policy::{BeelineWhenSeen, EvalPolicy, LearnedPolicy, OraclePolicy, TgtPolicy};
pub use metrics::{EpisodeResult, EvalReport, Group, soft_spl, spl};
pub use runner::{EvalError, EvalPolicyName, run_episode, run_eval, run_eval_learned};
