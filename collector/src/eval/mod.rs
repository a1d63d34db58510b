//! Evaluation: fixed episode sets on held-out homes, SPL and success rate, the paper's
//! scripted baselines and an oracle, and pictures of what the robot did.

mod episode_png;
mod episode_set;
mod eval_policy;
mod metrics;
mod runner;

pub use episode_png::write_episode_png;
pub use episode_set::{EpisodeSpec, episode_set};
pub use eval_policy::{BeelineWhenSeen, EvalPolicy, LearnedPolicy, OraclePolicy, TgtPolicy};
pub use metrics::{EpisodeResult, EvalReport, Group, soft_spl, spl};
pub use runner::{EvalError, EvalPolicyName, run_episode, run_eval, run_eval_learned};
