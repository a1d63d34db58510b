//! `sacnav-learner`: trains Soft Actor-Critic.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use sacnav_learner::{PendulumTrainerConfig, SacConfig, select_device, train_pendulum};

/// Trains Soft Actor-Critic on crops sampled from a sacnav replay store.
#[derive(Debug, Parser)]
#[command(version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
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
        /// Device: flex (burn's CPU backend).
        #[arg(long, default_value = "flex")]
        device: String,
        /// Write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Print nothing but the final line.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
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
            let dev = select_device(&device)?;
            eprintln!("learner: networks on {device} ({dev:?})");
            let tmp;
            let dir = match dir {
                Some(d) => {
                    if d.join("index.snv").exists() {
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
