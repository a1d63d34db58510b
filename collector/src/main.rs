//! `sacnav-collector`: one collector process.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::{Parser, ValueEnum};
use sacnav_collector::{CollectOptions, PolicyKind, SourceKind, collect};
use sacnav_shared::{Config, ProcessLog, RunDir};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Source {
    /// Deterministic frames derived from (collector id, episode, step), valid checksums,
    /// random episode lengths (`[collector]` episode_len_min..=episode_len_max).
    Synthetic,
    /// The simulator: episodes in generated training homes, driven by `--policy`, with the
    /// camera's RGB, depth and goal mask rendered into each frame (unless `--no-camera`).
    Sim,
}

/// Produces one frame per environment step and publishes it, zero-copy, to the run's replay.
///
/// The collector writes each frame in place into a loaned iceoryx2 sample. No frame is dropped:
/// while no replay is attached it waits; a replay whose queue stays full past
/// `collector.send_timeout_ms` is presumed dead, its resources are cleaned, and the frame goes
/// to the next replay that attaches. SIGINT/SIGTERM stop it cleanly after the current frame.
#[derive(Debug, Parser)]
#[command(name = "sacnav-collector", version, about, long_about)]
struct Args {
    /// Run directory shared with the replay (isolates this run's shared memory).
    #[arg(long)]
    dir: PathBuf,
    /// Where frames come from.
    #[arg(long, value_enum, default_value = "synthetic")]
    source: Source,
    /// Policy of the `sim` source.
    #[arg(long, value_enum, default_value = "random")]
    policy: PolicyKind,
    /// With the `sim` source: leave the camera off (image fields stay zero, success is decided
    /// geometrically). By default frames carry rendered RGB, depth and goal mask.
    #[arg(long)]
    no_camera: bool,
    /// With the `sim` source: environments stepped together by this process, their views
    /// rendered in one pass (faster per step on lavapipe). Environment k publishes as
    /// collector `--id` + k, so give collectors ids at least this far apart.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    envs: u32,
    /// Collector id (names its service; each live collector needs its own; with `--envs E`
    /// this process uses ids `--id` .. `--id` + E − 1).
    #[arg(long, default_value_t = 0)]
    id: u32,
    /// Config file (TOML); defaults apply to everything it leaves out.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Steps per second (0: as fast as possible).
    #[arg(long, default_value_t = 0.0)]
    rate: f64,
    /// Stop after this many steps (0: no limit); each step publishes one frame per environment.
    #[arg(long, default_value_t = 0)]
    frames: u64,
    /// Stop after this many seconds (0: no limit).
    #[arg(long, default_value_t = 0.0)]
    seconds: f64,
    /// Id of the first episode (default: from the clock, so a restarted collector never
    /// repeats an episode id).
    #[arg(long)]
    first_episode: Option<u64>,
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let args = Args::parse();
    ProcessLog::new("collector")
        .id(args.id.into())
        .run(|| collector(args))
}

fn collector(args: Args) -> anyhow::Result<()> {
    let config = Config::load(args.config.as_deref())?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    let source = match args.source {
        Source::Synthetic => SourceKind::Synthetic,
        Source::Sim => SourceKind::Sim {
            policy: args.policy,
            camera: !args.no_camera,
        },
    };
    let first_episode = args.first_episode.unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        // Millisecond clock in the high bits: ids grow across restarts, 2^20 episodes each.
        (now.as_millis() as u64) << 20
    });
    let opts = CollectOptions {
        source,
        envs: args.envs,
        id: args.id,
        rate: args.rate,
        frames: args.frames,
        seconds: args.seconds,
        first_episode,
    };
    let summary = collect(&RunDir::new(args.dir), &config, &opts, &stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}
