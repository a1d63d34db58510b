//! `sacnav-learner`: trains Soft Actor-Critic.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use sacnav_learner::{
    CropBatch, CropPrefetcher, CropSampler, NavNetSpec, PendulumTrainerConfig, SacConfig,
    choose_device, train_pendulum,
};
use sacnav_shared::{Config, NetPreset};

mod sacnav_learner_run;

use sacnav_learner_run::RunArgs;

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
    /// and a progress line to the terminal, and checkpoints every
    /// `learner.checkpoint_every` updates into `DIR/learner/checkpoints` (written whole, then
    /// renamed; SIGINT/SIGTERM checkpoint and stop). `--resume` continues from the newest
    /// complete checkpoint.
    Run(RunArgs),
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
    Bench {
        /// Run directory whose store is sampled.
        #[arg(long)]
        dir: PathBuf,
        /// Config file (TOML); default: the run directory's `config.toml` if there is one,
        /// else the defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Network preset: small or paper (default: `learner.preset`).
        #[arg(long)]
        preset: Option<String>,
        /// Observations the policy reads (the paper's ablations drop some): rgb, depth, mask
        /// (Det), lidar; the previous action, bump bit and goal are always read (default:
        /// `learner.modalities`).
        #[arg(long, value_delimiter = ',')]
        modalities: Option<Vec<String>>,
        /// Warm-up steps before each crop's trained steps (default: `learner.burn_in`).
        #[arg(long)]
        burn_in: Option<u32>,
        /// Crops per batch (default: `sampler.batch`).
        #[arg(long)]
        batch: Option<u32>,
        /// Trained steps per crop (default: `sampler.crop_len`).
        #[arg(long)]
        crop_len: Option<u32>,
        /// Timed updates (after two untimed ones).
        #[arg(long, default_value_t = 8)]
        updates: usize,
        /// Device (default: `learner.device`).
        #[arg(long)]
        device: Option<String>,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Run(args) => sacnav_learner_run::run(args),
        Command::Bench {
            dir,
            config,
            preset,
            modalities,
            burn_in,
            batch,
            crop_len,
            updates,
            device,
        } => {
            let path = config.or_else(|| Some(dir.join("config.toml")).filter(|p| p.is_file()));
            let mut raw = Config::load(path.as_deref())?.raw;
            if let Some(p) = preset {
                raw.learner.preset = p;
            }
            if let Some(m) = modalities {
                raw.learner.modalities = m.into_iter().filter(|m| !m.is_empty()).collect();
            }
            if let Some(b) = burn_in {
                raw.learner.burn_in = b;
            }
            if let Some(d) = device {
                raw.learner.device = d;
            }
            if let Some(b) = batch {
                raw.sampler.batch = b;
            }
            if let Some(c) = crop_len {
                raw.sampler.crop_len = c;
            }
            bench(&dir, &Config::from_raw(raw)?, updates)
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
            eprintln!("learner: networks on {chosen}");
            let dev = chosen.device;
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

/// Times SAC updates of `config`'s navigation network on crops from `dir`'s store.
fn bench(dir: &std::path::Path, config: &Config, updates: usize) -> anyhow::Result<()> {
    if updates == 0 {
        bail!("--updates must be positive");
    }
    let lc = &config.learner;
    let chosen = choose_device(&lc.device)?;
    eprintln!("learner: networks on {chosen}");
    let dev = chosen.device.clone();
    let sampler = CropSampler::open(dir, Some(&config.layout), 1)
        .with_context(|| format!("opening the store of {}", dir.display()))?;
    let layout = sampler.layout().clone();
    let (w, h) = layout.image_size();
    if lc.preset == NetPreset::Small && w != h {
        bail!("the small preset needs square images, the layout has {w}x{h}");
    }
    let spec = NavNetSpec::from_config(config);
    let (batch, crop_len) = (config.sampler.batch as usize, spec.crop_len(config));
    let mut sac = spec.sac(&dev, lc.seed);
    eprintln!(
        "learner: preset {} ({} parameters), {batch} crops of {crop_len} steps ({} burn-in)",
        lc.preset.name(),
        sac.num_params(),
        spec.burn_in
    );
    let mut prefetch = CropPrefetcher::spawn(sampler, CropBatch::new(&layout, batch, crop_len));
    let warmup = 2;
    let mut times = Vec::new();
    let mut input_ms = Vec::new();
    let mut started = std::time::Instant::now();
    let mut waited_before = std::time::Duration::ZERO;
    let mut last = None;
    for i in 0..warmup + updates {
        if i == warmup {
            started = std::time::Instant::now();
            waited_before = prefetch.waited();
        }
        let t = std::time::Instant::now();
        let crops = prefetch.next_batch()?;
        let t_input = std::time::Instant::now();
        let transitions = spec.transitions(&crops, &layout, sac.device())?;
        if i >= warmup {
            input_ms.push(t_input.elapsed().as_secs_f64() * 1e3);
        }
        prefetch.recycle(crops);
        last = Some(sac.update(&transitions));
        if i >= warmup {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let total = started.elapsed().as_secs_f64();
    let waited = (prefetch.waited() - waited_before).as_secs_f64();
    times.sort_by(f64::total_cmp);
    input_ms.sort_by(f64::total_cmp);
    let report = serde_json::json!({
        "preset": lc.preset.name(),
        "device": chosen.backend,
        "adapter": chosen.detail,
        "parameters": sac.num_params(),
        "batch": batch,
        "crop_len": crop_len,
        "burn_in": spec.burn_in,
        "updates": updates,
        "ms_per_update": times[times.len() / 2],
        "ms_inputs_per_update": input_ms[input_ms.len() / 2],
        "updates_per_s": updates as f64 / total,
        "sampled_steps_per_s": (updates * batch * crop_len) as f64 / total,
        "wait_fraction": waited / total,
        "last_update": last,
    });
    println!("{report}");
    Ok(())
}
