//! `sacnav-learner`: trains Soft Actor-Critic.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use sacnav_learner::{
    PendulumTrainerConfig, PublishArgs, SacConfig, TrainRun, UpdateBenchArgs, bench_updates,
    choose_device, publish_policy, train_pendulum,
};
use sacnav_shared::{Config, ProcessLog, RunDir};

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Run directory shared with the replay.
    #[arg(long)]
    dir: PathBuf,
    /// Config file (TOML); default: the run directory's `config.toml` if the replay wrote
    /// one, else the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Continue from the newest intact checkpoint in `DIR/learner/checkpoints` (complete, every
    /// file matching its checksum; a damaged one is reported and passed over).
    #[arg(long)]
    resume: bool,
    /// Stop after this many updates in total (0: no limit).
    #[arg(long, default_value_t = 0)]
    updates: u64,
    /// Stop once the replay has stored this many environment steps in all (0: no limit).
    #[arg(long, default_value_t = 0)]
    env_steps: u64,
    /// Stop after this many seconds (0: no limit).
    #[arg(long, default_value_t = 0.0)]
    seconds: f64,
}

/// Trains Soft Actor-Critic on crops sampled from a sacnav replay store.
#[derive(Debug, Parser)]
#[command(version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train on the replay of run directory `--dir` while collectors fill it: waits for the
    /// store and for `learner.min_stored_steps`, keeps sampled/inserted steps under
    /// `learner.max_sample_ratio`, writes metrics as JSON lines to `DIR/learner/metrics.jsonl`
    /// (and as TensorBoard scalars to `DIR/learner/events.out.tfevents.0.sacnav`) and a
    /// progress line to the terminal, and checkpoints every
    /// `learner.checkpoint_every` updates into `DIR/learner/checkpoints` (written whole with
    /// the checksum of every file, then renamed; one that fails, e.g. on a full disk, is
    /// reported with the newest intact one and tried again later; SIGINT/SIGTERM checkpoint
    /// and stop). `--resume` continues from the newest intact checkpoint.
    Run(RunArgs),
    /// Serve a fixed policy to the collectors of `--dir` without training: the actor of
    /// `--checkpoint`, or the untrained network; it stays on the weights service until
    /// SIGINT/SIGTERM, then prints what it served as JSON.
    Publish(PublishArgs),
    /// The reference check of the SAC implementation: the pendulum swing-up (Gym's
    /// Pendulum-v1 dynamics, reward and 200-step episodes), its frames written into a replay
    /// store in `--dir` and trained on crops from the sampler. Prints the learning curve (mean
    /// return of the last 10 episodes after each episode) and the final figure; `--json`
    /// writes `{"steps", "final_mean_return", "curve": [[step, mean_return], …], …}`.
    Pendulum {
        /// Environment steps.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Random steps before learning starts.
        #[arg(long, default_value_t = 1_000)]
        learning_starts: u64,
        /// Seed of the environment, networks and sampler.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Hidden layer widths, comma-separated.
        #[arg(long, default_value = "256,256", value_delimiter = ',')]
        hidden: Vec<usize>,
        /// Store directory (default: a fresh temporary one, removed afterwards).
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Device: flex (burn's CPU backend; small MLPs run fastest there), wgpu or auto.
        #[arg(long, default_value = "flex")]
        device: String,
        /// Write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Print nothing but the final line.
        #[arg(long)]
        quiet: bool,
    },
    /// Measure SAC updates of a navigation preset on crops sampled, ahead on a thread, from
    /// the store of run directory `--dir`. The network is the one `[learner]` of the config
    /// describes (the run directory's `config.toml`, or `--config`), with the flags below
    /// overriding it. Prints JSON: ms per update, updates/s, sampled steps/s and the fraction
    /// of wall time spent waiting for batches.
    Bench(UpdateBenchArgs),
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    // Tensors of several megabytes are made and dropped hundreds of times an update: keep the
    // freed memory for the next one instead of mapping and zeroing it again.
    sacnav_shared::keep_freed_heap();
    let cli = Cli::parse();
    ProcessLog::new("learner").run(|| command(cli))
}

fn command(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => run(args),
        Command::Publish(args) => {
            let stop = stop_flag()?;
            let summary = publish_policy(&args, &stop)?;
            println!("{}", serde_json::to_string(&summary)?);
            Ok(())
        }
        Command::Bench(args) => {
            let report = bench_updates(&args.dir, &args.config()?, args.updates)?;
            println!("{}", serde_json::to_string(&report)?);
            Ok(())
        }
        Command::Pendulum {
            steps,
            learning_starts,
            seed,
            hidden,
            dir,
            device,
            json,
            quiet,
        } => {
            if steps == 0 {
                bail!("--steps must be positive");
            }
            if hidden.is_empty() || hidden.contains(&0) {
                bail!("--hidden needs positive widths, got {hidden:?}");
            }
            let chosen = choose_device(&device)?;
            tracing::info!("networks on {chosen}");
            let dev = chosen.device;
            let tmp;
            let dir = match dir {
                Some(d) => {
                    if d.join(sacnav_store::format::INDEX_FILE).exists() {
                        bail!(
                            "{} already holds a store; give an empty directory",
                            d.display()
                        );
                    }
                    d
                }
                None => {
                    tmp = tempfile::tempdir().context("creating a temporary store directory")?;
                    tmp.path().to_path_buf()
                }
            };
            let config = PendulumTrainerConfig {
                steps,
                learning_starts,
                seed,
                sac: SacConfig {
                    hidden,
                    ..SacConfig::default()
                },
                ..PendulumTrainerConfig::default()
            };
            let report = train_pendulum(&config, &dir, &dev, |step, mean, last| {
                if !quiet {
                    println!(
                        "step {step:>6}  mean return (last 10) {mean:>8.1}  alpha {:.3}  entropy {:>6.2}  q {:>8.1}",
                        last.alpha, last.entropy, last.q_mean
                    );
                }
            })?;
            println!(
                "pendulum: {} steps, {} updates ({:.1} updates/s), {:.0} s; final mean return over the last 10 episodes: {:.1}",
                report.steps,
                report.updates,
                report.updates_per_s,
                report.seconds,
                report.final_mean_return
            );
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&report)?;
                std::fs::write(&path, text)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            Ok(())
        }
    }
}

/// `run`: trains until SIGINT/SIGTERM or a limit, then prints the summary as JSON.
fn run(args: RunArgs) -> anyhow::Result<()> {
    if !args.seconds.is_finite() || args.seconds < 0.0 {
        bail!("--seconds must be non-negative, got {}", args.seconds);
    }
    let run = TrainRun {
        dir: RunDir::new(args.dir),
        resume: args.resume,
        updates: args.updates,
        env_steps: args.env_steps,
        seconds: args.seconds,
    };
    let config = Config::load(run.dir.config_or(args.config).as_deref())?;
    let stop = stop_flag()?;
    if let Some(summary) = run.train(&config, &stop)? {
        println!("{}", serde_json::to_string(&summary)?);
    }
    Ok(())
}

/// A flag that SIGINT and SIGTERM set.
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    Ok(stop)
}
