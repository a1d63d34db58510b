//! The command line of `sacnav launch`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

/// Where collectors take their frames from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Source {
    /// Synthetic frames (no simulator): for throughput and fault tests.
    Synthetic,
    /// The simulator's episodes.
    Sim,
}

impl Source {
    /// Its name on the collector's command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Synthetic => "synthetic",
            Self::Sim => "sim",
        }
    }
}

/// How `sim` collectors drive the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// Uniform random actions.
    Random,
    /// Drive straight, turn away from obstacles.
    Roomba,
    /// The learner's newest published weights.
    Learned,
}

impl PolicyArg {
    /// Its name on the collector's command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Roomba => "roomba",
            Self::Learned => "learned",
        }
    }
}

/// What `sacnav launch --help` says about it.
pub const LAUNCH_HELP: &str = "\
Starts a sacnav run: one replay, N collectors and optionally the learner, supervised.

Runs for S seconds (0: until Ctrl-C / SIGTERM), restarts any process that dies (and logs
it), prints a status line every second, and on exit stops the collectors, the learner (which
checkpoints), then the replay (which commits what it holds), and removes the run's
shared-memory leftovers. A restarted replay recovers every committed unroll; meanwhile the
collectors wait (their frames are re-sent, not dropped) and the learner trains on what is
stored. A process that dies within 5 s of its start 5 times in a row (not counting SIGKILL
and SIGTERM from outside) is crash-looping: the run stops, its log's last lines are shown,
and the exit status is 1, as it is when the run stored no frame. The run directory keeps the
shards (or a `shards` symlink to /dev/shm), logs/, learner/ (metrics and checkpoints), the
pid of every process while it runs (pids/), and the replay's status files.

Collectors of your own: `--external-collectors --collectors 0` starts only the replay (and
the learner with --learner) for collectors run outside the launch, such as Python processes
publishing with `sacnav.FramePublisher` (python/examples/torch_sac.py runs it so).

Across machines: `--listen` also runs `sacnav-bridge import` next to the replay, so that
collector machines can feed it; `--remote-collectors` runs, on a collector machine, only the
collectors and `sacnav-bridge export`, which carries their frames to the import at that
address and the learner's weights back (no replay, no learner there). Both sides need the
same config (its [layout] at least) and the same --run name. The links are mutual TLS with
the run's certificates (`sacnav-bridge certs`, named in the config's [bridge] table), or plain
TCP with --plain-tcp.

With --updates or --env-steps the run ends when the learner has spent that budget (and
--seconds, if given, still caps it): a learner that exits cleanly is not restarted then.

Exit status: 0 for a run that stored frames (or, on a collector machine, passed frames on),
1 for a crash loop, a replay that did not start, a refused collector machine or a run that
stored no frame, 2 for a bad command line.";

/// The options of `sacnav launch` (see [`LAUNCH_HELP`]).
#[derive(Debug, Clone, Args)]
pub struct LaunchArgs {
    /// Collector processes (at least 1; 0 allowed with --listen or --external-collectors).
    #[arg(long, default_value_t = 3)]
    pub collectors: u32,
    /// Run time in seconds, 0 = until interrupted.
    #[arg(long, default_value_t = 0)]
    pub seconds: u64,
    /// Frame source of the collectors.
    #[arg(long, value_enum, default_value_t = Source::Synthetic)]
    pub source: Source,
    /// Run directory.
    #[arg(long, default_value = "runs/latest")]
    pub dir: PathBuf,
    /// TOML config for every process (default: built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Steps per second per collector, 0 = as fast as possible.
    #[arg(long, default_value_t = 0.0)]
    pub rate: f64,
    /// With --source sim: environments each collector steps together, their views rendered in
    /// one pass; collector i publishes as ids i*E .. i*E+E-1.
    #[arg(long, default_value_t = 1)]
    pub envs: u32,
    /// Also run the SAC learner on the replay (restarted with --resume if it dies; SIGTERM
    /// makes it checkpoint); with --source sim the collectors act with its published weights.
    #[arg(long)]
    pub learner: bool,
    /// With --learner: end the run once the learner has made this many updates in all (it
    /// checkpoints and exits; a learner restarted meanwhile resumes towards the same count).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub updates: Option<u64>,
    /// With --learner: end the run once the replay has stored this many environment steps in
    /// all (the learner checkpoints and exits).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub env_steps: Option<u64>,
    /// Policy of sim collectors (default: learned with --learner, else random).
    #[arg(long, value_enum)]
    pub policy: Option<PolicyArg>,
    /// Also run the bridge's import on this endpoint (tls/ADDR:PORT, e.g. tls/0.0.0.0:7447,
    /// with the run's certificates in the config's [bridge] table; tcp/ADDR:PORT with
    /// --plain-tcp) for collectors on other machines; --collectors may be 0.
    #[arg(long, value_name = "EP", conflicts_with = "remote_collectors")]
    pub listen: Option<String>,
    /// Collectors started outside this launch feed its replay (Python collectors with
    /// `sacnav.FramePublisher`, a `sacnav-collector` run by hand): --collectors may be 0, and
    /// the run then starts only the replay (and the learner, with --learner).
    #[arg(long, conflicts_with = "remote_collectors")]
    pub external_collectors: bool,
    /// A collector machine: run the collectors and the bridge's export to the import at this
    /// endpoint (tls/HOST:PORT; tcp/HOST:PORT with --plain-tcp); with --policy learned they
    /// act with the weights of the learner on the replay's machine.
    #[arg(long, value_name = "EP")]
    pub remote_collectors: Option<String>,
    /// The bridge's links in plain TCP, with neither encryption nor authentication (only on
    /// a network where everyone who reaches the import may send frames).
    #[arg(long)]
    pub plain_tcp: bool,
    /// With --remote-collectors: the first collector id of this machine; its collectors use
    /// ids F .. F+N*E-1, which no other machine may use.
    #[arg(long, value_name = "F", default_value_t = 1000)]
    pub first_id: u32,
    /// The run's name on the network, the same on both sides.
    #[arg(long = "run", value_name = "NAME", default_value = "sacnav")]
    pub run_name: String,
    /// Directory of the sacnav binaries (default: $SACNAV_BIN, else this program's own).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}

impl LaunchArgs {
    /// The launch of a learning run on this machine (what `sacnav train` and `sacnav soak`
    /// run): the replay, the learner and `collectors` sim collectors of `envs` environments
    /// acting with its weights, for `seconds` (0: until stopped).
    pub fn learning(
        dir: PathBuf,
        config: Option<PathBuf>,
        collectors: u32,
        envs: u32,
        seconds: u64,
        bin_dir: Option<PathBuf>,
    ) -> Self {
        Self {
            collectors,
            seconds,
            source: Source::Sim,
            dir,
            config,
            rate: 0.0,
            envs,
            learner: true,
            updates: None,
            env_steps: None,
            policy: None,
            listen: None,
            external_collectors: false,
            remote_collectors: None,
            plain_tcp: false,
            first_id: 0,
            run_name: "sacnav".into(),
            bin_dir,
        }
    }
}
