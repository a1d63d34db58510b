//! The command line of `sacnav train`.

use std::path::PathBuf;

use clap::Args;

/// What `sacnav train --help` says about it.
pub const TRAIN_HELP: &str = "\
Trains a navigation policy and leaves a report: replay, learner and learned collectors for M
minutes (under `sacnav launch`), held-out evaluations of the newest intact checkpoint while it
trains (on one core at low priority, evenly spaced; the best one kept in report/best/), then
that checkpoint, the last one and the baselines on the same test episodes.

DIR/report/ then holds curve.png (held-out success and SPL, the collectors' recent success
and return, against environment steps and wall time), final.json and final.md (learned,
learned-last, random, roomba, tgt, oracle on the same test episodes), episodes/ (pictures
of the learned policy) and index.md, which shows it all. DIR must not hold an earlier run.

Ctrl-C (or SIGTERM) ends the training early and still makes the final evaluation and the
report; a second one skips them (exit status 130). Exit status: 0 with a report, 1 when the
run or a report step failed, 2 for a bad command line or a DIR that holds a run.";

/// The options of `sacnav train` (see [`TRAIN_HELP`]).
#[derive(Debug, Clone, Args)]
pub struct TrainArgs {
    /// Training time in minutes.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..))]
    pub minutes: u64,
    /// Training time in seconds instead (for short checks).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub seconds: Option<u64>,
    /// Run directory, new or empty.
    #[arg(long, default_value = "runs/train")]
    pub dir: PathBuf,
    /// TOML config for every process (default: built-in defaults, the paper's task).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Collector processes.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub collectors: u32,
    /// Environments each collector steps together.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    pub envs: u32,
    /// Held-out evaluations while training, evenly spaced.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub evals: u32,
    /// Episodes per floor of the validation split for each of them.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub heldout_episodes: u32,
    /// Episodes per floor of the test split for the final table.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub final_episodes: u32,
    /// Directory of the sacnav binaries (default: $SACNAV_BIN, else this program's own).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}
