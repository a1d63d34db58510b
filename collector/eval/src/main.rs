//! `sacnav-eval`: a policy on a fixed, seeded episode set of held-out homes.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Parser, ValueEnum};
use sacnav_eval::{
    EvalPolicyName, EvalReport, SplitArg, episode_set, run_eval, run_eval_learned_blanking,
    threads_or_every_core, write_episode_pages, write_episode_videos,
};
use sacnav_policy::{NavNetSpec, policy_bytes_from_checkpoint, resolve_checkpoint};
use sacnav_shared::{CollisionMode, Config, Modality, ProcessLog};
use sacnav_sim::home::Split;

/// Evaluate a policy on a fixed, seeded episode set of a split: success rate, SPL, soft SPL,
/// collisions, by goal class and start distance. Prints a Markdown table; writes JSON
/// (`--json`) and pictures with an index page (`--out`). The same policy and episode set
/// give the same numbers on any number of threads.
#[derive(Debug, Parser)]
#[command(name = "sacnav-eval", version, about, long_about)]
struct Args {
    /// Policy: random, roomba, tgt (topological graph traversal), oracle, or learned (with
    /// `--checkpoint`).
    #[arg(long, value_parser = parse_policy)]
    policy: EvalPolicyName,
    /// Split: test (the fixed test homes), validation or train.
    #[arg(long, value_parser = parse_split, default_value = "test")]
    split: SplitArg,
    /// Collision mode.
    #[arg(long, value_parser = parse_mode, default_value = "stuck")]
    mode: ModeArg,
    /// Episodes per floor.
    #[arg(long, default_value_t = 10)]
    episodes_per_floor: usize,
    /// Checkpoint of a learned policy: a checkpoint, a checkpoints folder or a run directory
    /// (its newest complete checkpoint is taken).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Write the report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write episode pictures and an index page here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes drawn (the first ones of the set).
    #[arg(long, default_value_t = 12)]
    pictures: usize,
    /// Videos of the first N episodes (animated GIFs in `--out`: the camera view beside the
    /// goal mask, the LiDAR scan and the map with the path so far, step by step, with the
    /// step, reward and outcome written on it); the index page shows them.
    #[arg(long, value_name = "N", default_value_t = 0, visible_alias = "videos")]
    video: usize,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Config file (TOML); for a learned policy, the one the learner trained with.
    #[arg(long)]
    config: Option<PathBuf>,
    /// An ablation of a learned policy: these observations (comma-separated, of rgb, depth,
    /// mask, lidar) are zeroed in every frame it reads, so the report shows what it does
    /// without them; its policy is named e.g. `learned-blank-mask`.
    #[arg(long, value_delimiter = ',', value_parser = parse_modality)]
    blank: Vec<Modality>,
}

fn parse_modality(value: &str) -> Result<Modality, String> {
    Modality::ALL[..4]
        .iter()
        .copied()
        .find(|m| m.name() == value)
        .ok_or_else(|| format!("unknown observation {value:?}; known: rgb, depth, mask, lidar"))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModeArg {
    /// Motion into an obstacle stops at contact.
    Stuck,
    /// Motion slides along the obstacle.
    Slide,
}

/// `value` as one of `T`'s names, or an error that lists them.
fn parse_known<T: ValueEnum>(what: &str, value: &str) -> Result<T, String> {
    T::from_str(value, false).map_err(|_| {
        let known: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        format!("unknown {what} {value:?}; known: {}", known.join(", "))
    })
}

fn parse_policy(value: &str) -> Result<EvalPolicyName, String> {
    parse_known("policy", value)
}

fn parse_split(value: &str) -> Result<SplitArg, String> {
    parse_known("split", value)
}

fn parse_mode(value: &str) -> Result<ModeArg, String> {
    parse_known("mode", value)
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let args = Args::parse();
    ProcessLog::new("eval").run(|| evaluate(args))
}

fn evaluate(a: Args) -> anyhow::Result<()> {
    let split = Split::from(a.split);
    let split_name = split.name();
    let mut config = Config::load(a.config.as_deref())?;
    config.sim.collision = match a.mode {
        ModeArg::Stuck => CollisionMode::Stuck,
        ModeArg::Slide => CollisionMode::Slide,
    };
    let mode_name = config.sim.collision.name();
    let specs = episode_set(split, a.episodes_per_floor, &config.home);
    if specs.is_empty() {
        bail!(
            "the episode set is empty (--episodes-per-floor {})",
            a.episodes_per_floor
        );
    }
    if a.video > 0 && a.out.is_none() {
        bail!("--video {} needs --out DIR for its GIFs", a.video);
    }
    let threads = threads_or_every_core(a.threads);
    let start = Instant::now();
    if !a.blank.is_empty() && a.policy != EvalPolicyName::Learned {
        bail!("--blank is an ablation of a learned policy: it needs --policy learned");
    }
    let mut record = None;
    let results = match (a.policy, &a.checkpoint) {
        (EvalPolicyName::Learned, None) => bail!("--policy learned needs --checkpoint DIR"),
        (EvalPolicyName::Learned, Some(dir)) => {
            if !dir.is_dir() {
                bail!("checkpoint directory {} does not exist", dir.display());
            }
            let Some(ckpt) = resolve_checkpoint(dir) else {
                bail!(
                    "no complete checkpoint in {} (nor in its learner/checkpoints)",
                    dir.display()
                );
            };
            let spec = NavNetSpec::from_config(&config);
            let weights = policy_bytes_from_checkpoint(&spec, &ckpt).with_context(|| {
                format!(
                    "loading {} (evaluate with the config the learner trained with)",
                    ckpt.display()
                )
            })?;
            tracing::info!("the learned policy of {}", ckpt.display());
            let results = run_eval_learned_blanking(&config, &weights, &a.blank, &specs, threads)?;
            record = Some(weights);
            results
        }
        (policy, _) => run_eval(&config, policy, &specs, threads)?,
    };
    let secs = start.elapsed().as_secs_f64();
    let blanked: Vec<&str> = a.blank.iter().map(|m| m.name()).collect();
    let name = match blanked.is_empty() {
        true => a.policy.name().to_string(),
        false => format!("{}-blank-{}", a.policy.name(), blanked.join("-")),
    };
    let report = EvalReport::new(&name, split_name, mode_name, &results);
    let table = report.markdown();
    println!("{table}");
    tracing::info!(
        "{} episodes in {secs:.1} s on {threads} threads",
        results.len()
    );
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &a.out {
        if a.video > 0 {
            let shown = &specs[..a.video.min(specs.len())];
            let weights = record.as_deref().map(|w| (w, a.blank.as_slice()));
            let videos = write_episode_videos(&config, a.policy, weights, shown, dir, threads)
                .context("writing the episode videos")?;
            tracing::info!("{} episode videos in {}", videos.len(), dir.display());
        }
        let title = format!("{name} on the {split_name} split ({mode_name} mode)");
        let pictures = a.pictures.max(a.video);
        write_episode_pages(dir, &title, &table, &results, pictures, &config.home)?;
    }
    Ok(())
}
