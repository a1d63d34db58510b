//! `sacnav-sim`: look at the simulator: a generated home, what the robot sees, one episode.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use sacnav_shared::Config;
use sacnav_sim::tools::{home_summary, rollout, write_views};
use sacnav_sim::{Policy, RandomPolicy, RoombaPolicy};

/// The sacnav simulator's inspection tools: generated homes, camera views and seeded
/// episodes, each printed as JSON.
#[derive(Debug, Parser)]
#[command(name = "sacnav-sim", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ScriptedPolicy {
    /// Uniformly random twists within the limits.
    Random,
    /// Straight until a collision, then turn a random way until free.
    Roomba,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate home `--seed` and draw it top-down into a PNG (rooms coloured by type, walls
    /// black, narrow doors red, goal objects labelled; `*` marks a misplaced one). Prints a
    /// JSON summary.
    Home {
        /// Home seed (train below 1000000, validation below 1100000, test above).
        #[arg(long)]
        seed: u64,
        /// Output PNG file.
        #[arg(long)]
        png: PathBuf,
        /// Config file (TOML) with a `[home]` table.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Render what the robot sees: run episode `--seed` with the Roomba policy and write the
    /// RGB, depth and goal-mask images of a few of its poses (`view-NN-rgb.png`, `-depth.png`,
    /// `-mask.png`) and a top-down picture of the floor with the path (`path.png`).
    View {
        /// Episode seed.
        #[arg(long)]
        seed: u64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Poses written.
        #[arg(long, default_value_t = 4)]
        poses: usize,
        /// Steps between them.
        #[arg(long, default_value_t = 12)]
        every: usize,
        /// Config file (TOML).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Run one episode (seeded by `--seed`) with a seeded scripted policy and write the
    /// trajectory as JSON: `{"seed", "home", "floor", "goal_class", "start_distance",
    /// "start_pose", "steps": [{"pose", "action", "reward", "reward_parts", "collision",
    /// "distance", "success"}]}`. The same seed gives byte-identical output.
    Rollout {
        /// Episode seed.
        #[arg(long)]
        seed: u64,
        /// Most steps (the episode may end earlier on success).
        #[arg(long, default_value_t = 100)]
        steps: u32,
        /// Output JSON file.
        #[arg(long)]
        json: PathBuf,
        /// Policy.
        #[arg(long, value_enum, default_value = "random")]
        policy: ScriptedPolicy,
        /// Config file (TOML).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

fn main() -> anyhow::Result<()> {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    match Cli::parse().command {
        Command::Home { seed, png, config } => {
            let config = Config::load(config.as_deref())?;
            let summary = home_summary(seed, &config.home, &png)?;
            println!("{}", serde_json::to_string(&summary)?);
        }
        Command::View {
            seed,
            out,
            poses,
            every,
            config,
        } => {
            let config = Config::load(config.as_deref())?;
            let summary = write_views(&config, seed, poses, every, &out)?;
            println!("{}", serde_json::to_string(&summary)?);
        }
        Command::Rollout {
            seed,
            steps,
            json,
            policy,
            config,
        } => {
            let config = Config::load(config.as_deref())?;
            let mut policy: Box<dyn Policy> = match policy {
                ScriptedPolicy::Random => Box::new(RandomPolicy::new(seed, &config.sim)),
                ScriptedPolicy::Roomba => Box::new(RoombaPolicy::new(seed, &config.sim)),
            };
            let result = rollout(&config, seed, steps, policy.as_mut())?;
            std::fs::write(&json, serde_json::to_string_pretty(&result)?)
                .with_context(|| format!("writing {}", json.display()))?;
        }
    }
    Ok(())
}
