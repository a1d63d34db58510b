//! `sacnav-learner`: trains Soft Actor-Critic.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use sacnav_learner::{
    CropBatch, CropPrefetcher, CropSampler, NavEncoderConfig, NavInput, NavInputConfig,
    PendulumTrainerConfig, Sac, SacConfig, Transitions, select_device, train_pendulum,
};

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
    /// Measure SAC updates of the `small` navigation preset (images pooled to 16×16, LSTM
    /// 128) on crops sampled, ahead on a thread, from the store of run directory `--dir`.
    /// Prints JSON: ms per update, updates/s, sampled steps/s and the fraction of wall time
    /// spent waiting for batches.
    Bench {
        /// Run directory whose store is sampled (frames with RGB, depth, mask and LiDAR).
        #[arg(long)]
        dir: PathBuf,
        /// Crops per batch.
        #[arg(long, default_value_t = 32)]
        batch: usize,
        /// Steps per crop.
        #[arg(long, default_value_t = 20)]
        crop_len: usize,
        /// Timed updates (after two untimed ones).
        #[arg(long, default_value_t = 8)]
        updates: usize,
        /// Observations the policy reads (the paper's ablations drop some): rgb, depth, mask
        /// (Det), lidar; the previous action, bump bit and goal are always read.
        #[arg(long, default_value = "rgb,depth,mask,lidar", value_delimiter = ',')]
        modalities: Vec<String>,
        /// Device: flex (burn's CPU backend).
        #[arg(long, default_value = "flex")]
        device: String,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Run(args) => sacnav_learner_run::run(args),
        Command::Bench {
            dir,
            batch,
            crop_len,
            updates,
            modalities,
            device,
        } => bench(&dir, batch, crop_len, updates, &modalities, &device),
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

/// Times SAC updates of the `small` navigation preset on crops from `dir`'s store.
fn bench(
    dir: &std::path::Path,
    batch: usize,
    crop_len: usize,
    updates: usize,
    modalities: &[String],
    device: &str,
) -> anyhow::Result<()> {
    if batch == 0 || crop_len < 2 || updates == 0 {
        bail!("--batch and --updates must be positive and --crop-len at least 2");
    }
    let dev = select_device(device)?;
    eprintln!("learner: networks on {device} ({dev:?})");
    let sampler = CropSampler::open(dir, None, 1)
        .with_context(|| format!("opening the store of {}", dir.display()))?;
    let layout = sampler.layout().clone();
    let mut input = NavInputConfig {
        rgb: false,
        depth: false,
        mask: false,
        lidar: false,
        ..NavInputConfig::default()
    };
    for m in modalities {
        match m.as_str() {
            "rgb" => input.rgb = true,
            "depth" => input.depth = true,
            "mask" | "det" => input.mask = true,
            "lidar" => input.lidar = true,
            "" => {}
            other => bail!("--modalities: unknown modality '{other}' (rgb, depth, mask, lidar)"),
        }
    }
    let (w, h) = layout.image_size();
    if w != h {
        bail!("the small preset needs square images, the layout has {w}x{h}");
    }
    let encoder = NavEncoderConfig::small(input.clone(), w);
    let sac_config = SacConfig {
        hidden: vec![128],
        ..SacConfig::default()
    };
    let mut sac = Sac::new(sac_config, 2, &dev, 1, |d, _| encoder.init(d));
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
        let obs = NavInput::from_crops(&crops, &layout, &input, sac.device())?;
        if i >= warmup {
            input_ms.push(t_input.elapsed().as_secs_f64() * 1e3);
        }
        let transitions = Transitions::with_input(&crops, &input.act_scale, obs, sac.device())?;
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
        "preset": "small",
        "device": device,
        "batch": batch,
        "crop_len": crop_len,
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
