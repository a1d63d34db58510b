//! The command line of `sacnav soak`.

use std::path::PathBuf;

use clap::Args;

/// What `sacnav soak --help` says about it.
pub const SOAK_HELP: &str = "\
A soak of the learning loop under faults: `sacnav launch` runs the replay, the learner and sim
collectors acting with the learner's weights, while the soak SIGKILLs a collector every few
seconds, the replay every few minutes and the learner every few minutes.

Collector 0 is never killed (it is the long-lived collector whose memory is watched); the
others are the victims. A learner kill waits until the running learner has written a checkpoint
since it started, so that each kill is followed by a resume; the last minute (a tenth of a
short soak) has no kills. At the end the run is stopped and checked:
  - `sacnav-replay verify` finds no bad frame and no other problem;
  - the replay was restarted after every replay kill;
  - the learner resumed from a checkpoint after every kill (learner/starts.jsonl), each resume
    from at least as many updates as the one before, and it ended with more updates than it
    last resumed from;
  - no process leaks: the resident memory (VmRSS) of every replay, learner and collector-0
    process grew by less than 10 % between its first sample at or after minute 5 (a quarter
    of the soak, if that is sooner) and at least a minute of its age, and its last sample
    (every 5 s) at least a minute later, and so did its anonymous memory (RssAnon, which
    leaves out the store's shared pages), unless by less than 1 MiB; a process killed sooner
    is not judged, but collector 0 must be;
  - after the run's shared memory is cleaned nothing of it is left in /dev/shm.
The figures (kills of each kind, restarts, frames, bad frames, memory at both moments, the
checks) go to DIR/soak.json and to standard output; the launcher's status lines go to
DIR/logs/launcher.out. Exit status: 0 when every check passed, 1 when one failed (or the soak
was interrupted), 2 for a bad command line or a DIR that is not empty.";

/// The options of `sacnav soak` (see [`SOAK_HELP`]).
#[derive(Debug, Clone, Args)]
pub struct SoakArgs {
    /// Soak length in minutes.
    #[arg(long, required_unless_present = "seconds", value_parser = clap::value_parser!(u64).range(1..))]
    pub minutes: Option<u64>,
    /// Soak length in seconds instead (for short checks; a soak under 2.5 minutes judges no
    /// process's memory and so fails).
    #[arg(long, conflicts_with = "minutes", value_parser = clap::value_parser!(u64).range(1..))]
    pub seconds: Option<u64>,
    /// Run directory, new or empty.
    #[arg(long, default_value = "runs/soak")]
    pub dir: PathBuf,
    /// TOML config for every process (default: built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Collector processes, at least 2 (collector 0 is never killed).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(2..))]
    pub collectors: u32,
    /// Environments each collector steps.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    pub envs: u32,
    /// Seconds between collector kills.
    #[arg(long, value_name = "S", default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..))]
    pub collector_every: u64,
    /// Seconds between replay kills, the first after half of it.
    #[arg(long, value_name = "S", default_value_t = 240, value_parser = clap::value_parser!(u64).range(1..))]
    pub replay_every: u64,
    /// Seconds between learner kills.
    #[arg(long, value_name = "S", default_value_t = 240, value_parser = clap::value_parser!(u64).range(1..))]
    pub learner_every: u64,
    /// Seed of the choice of collector victims (default: from the clock).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Directory of the sacnav binaries (default: $SACNAV_BIN, else this program's own).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}
