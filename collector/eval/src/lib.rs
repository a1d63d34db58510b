//! The sacnav evaluation suite: fixed, seeded episode sets on held-out homes
//! ([`episode_set`]), run in parallel and deterministically ([`run_eval`],
//! [`run_eval_learned`]) with the paper's scripted baselines (random, Roomba, topological
//! graph traversal), a geodesic oracle or a learner checkpoint's actor, scored by success
//! rate, SPL and soft SPL by goal class and start distance ([`EvalReport`]), with pictures of
//! what the robot did ([`write_episode_pages`]) and videos of it ([`write_episode_videos`]:
//! camera, goal mask, LiDAR and map, step by step); and the report of a training run: progress
//! samples and held-out evaluations while it trains ([`ProgressSample`], [`HeldOutPoint`]),
//! the final table of the learned policy next to the baselines ([`final_evaluation`]), and the
//! learning curve with the page that shows it all ([`write_report`]); and learners side by
//! side, sacnav's and its peers', on the same held-out episodes ([`write_peer_curves_png`]).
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

mod band_chart;
mod curve_png;
mod episode_frame;
mod episode_gif;
mod episode_outcome;
mod episode_pages;
mod episode_png;
mod episode_progress;
mod episode_run;
mod episode_video;
mod eval_policy;
mod final_evaluation;
mod final_report;
mod held_out;
mod human_rows;
mod json_lines;
mod metrics;
mod peer_curve;
mod peer_curves_png;
mod plot_font;
mod report_index;
mod runner;
mod split_arg;
mod time_to_sr;
mod train_progress;
mod view_camera;

pub use band_chart::{BAND_CHART_SIZE, BandChart, BandPoint, BandSeries, band_color};
pub use curve_png::{
    COLLECTORS_COLOR, CURVE_SIZE, CurvePngError, HELD_OUT_SPL_COLOR, HELD_OUT_SR_COLOR,
    write_curve_png,
};
pub use episode_frame::EpisodeFrame;
pub use episode_gif::{EpisodeGif, EpisodeGifError};
pub use episode_outcome::EpisodeOutcome;
pub use episode_pages::{EpisodePagesError, write_episode_pages};
pub use episode_png::write_episode_png;
pub use episode_progress::EpisodeProgress;
pub use episode_run::EpisodeRun;
pub use episode_video::{
    EpisodeVideoError, VIDEO_VIEW_SIDE, video_name, write_episode_video, write_episode_videos,
};
pub use eval_policy::{BeelineWhenSeen, EvalPolicy, LearnedPolicy, OraclePolicy, TgtPolicy};
pub use final_evaluation::{
    FINAL_POLICIES, FinalEvaluationError, final_evaluation, final_markdown,
};
pub use final_report::FinalReport;
pub use held_out::{HeldOutError, HeldOutPoint};
pub use json_lines::{JsonLinesError, append_json_line, read_json_lines};
pub use metrics::{DistanceGroup, EpisodeResult, EvalReport, Group, SPL_SHORTEST_PATH, soft_spl};
pub use peer_curve::{CurvePoint, PeerCurve, PeerCurveError};
pub use peer_curves_png::{PEER_CURVES_SIZE, write_peer_curves_png};
pub use plot_font::{PlotFontError, register_plot_font};
pub use report_index::{ReportError, ReportSummary, write_report};
pub use runner::{
    EvalError, EvalPolicyName, run_episode, run_eval, run_eval_learned, run_eval_learned_blanking,
    threads_or_every_core,
};
pub use sacnav_sim::{EpisodeSpec, episode_set, spl};
pub use split_arg::SplitArg;
pub use time_to_sr::{SR_THRESHOLDS, SrReached, TimeToSr};
pub use train_progress::{ProgressError, ProgressSample, run_start_unix_s};
pub use view_camera::{VIEW_SIDE_MAX, ViewCamera, ViewCameraError, ViewImages};
