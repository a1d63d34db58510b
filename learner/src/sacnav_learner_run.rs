//! `sacnav-learner run`: training on a live replay.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use sacnav_learner::{
    CropBatch, CropPrefetcher, CropSampler, NavEncoder, NavNetSpec, Sac, SacStats,
    WeightsPublisher, choose_device, latest_checkpoint, policy_to_bytes, remove_incomplete,
    write_checkpoint,
};
use sacnav_shared::{Config, NetPreset, RunIpc};

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run directory shared with the replay.
    #[arg(long)]
    dir: PathBuf,
    /// Config file (TOML); default: the run directory's `config.toml` if the replay wrote
    /// one, else the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Continue from the newest complete checkpoint in `DIR/learner/checkpoints`.
    #[arg(long)]
    resume: bool,
    /// Stop after this many updates in total (0: no limit).
    #[arg(long, default_value_t = 0)]
    updates: u64,
    /// Stop after this many seconds (0: no limit).
    #[arg(long, default_value_t = 0.0)]
    seconds: f64,
}

/// Where the learner keeps its files in a run directory.
fn learner_dir(run: &Path) -> PathBuf {
    run.join("learner")
}

/// Runs the learner until stopped.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    if !args.seconds.is_finite() || args.seconds < 0.0 {
        bail!("--seconds must be non-negative, got {}", args.seconds);
    }
    let config_path = args.config.clone().or_else(|| {
        let p = args.dir.join("config.toml");
        p.is_file().then_some(p)
    });
    let config = Config::load(config_path.as_deref())?;
    let lc = &config.learner;
    let chosen = choose_device(&lc.device)?;
    eprintln!("learner: networks on {chosen}");
    let device = chosen.device.clone();
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    let started = Instant::now();
    let deadline = (args.seconds > 0.0).then(|| started + Duration::from_secs_f64(args.seconds));
    let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);

    // The store, once the replay made it, and enough steps in it.
    let sampler = loop {
        match CropSampler::open(&args.dir, Some(&config.layout), lc.seed ^ 0x5A3B) {
            Ok(s) => break s,
            Err(e) => {
                if stop.load(Ordering::Relaxed) || out_of_time() {
                    eprintln!("learner: stopped while waiting for a replay store ({e})");
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    };
    let mut announced = false;
    while sampler.counters().committed_frames < lc.min_stored_steps {
        if !announced {
            eprintln!(
                "learner: waiting for {} stored steps (learner.min_stored_steps)",
                lc.min_stored_steps
            );
            announced = true;
        }
        if stop.load(Ordering::Relaxed) || out_of_time() {
            eprintln!("learner: stopped before training started");
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(100));
    }

    let layout = config.layout.clone();
    let (w, h) = layout.image_size();
    if lc.preset == NetPreset::Small && (lc.rgb || lc.depth || lc.mask) && w != h {
        bail!("the small preset needs square images, the layout has {w}x{h}");
    }
    let spec = NavNetSpec::from_config(&config);
    let run_ipc = RunIpc::for_dir(&args.dir)?;
    let mut weights = WeightsPublisher::connect(&run_ipc, spec.hash(&config))?;
    let mut sac: Sac<NavEncoder> = spec.sac(&device, lc.seed);
    eprintln!(
        "learner: preset {} ({} parameters), crops of {} steps ({} burn-in)",
        lc.preset.name(),
        sac.num_params(),
        spec.crop_len(&config),
        spec.burn_in
    );
    let dir = learner_dir(&args.dir);
    let checkpoints = dir.join("checkpoints");
    let mut sampled_steps = 0u64;
    let mut resumed_from = None;
    for half in remove_incomplete(&checkpoints)? {
        eprintln!(
            "learner: removed the half-written checkpoint {}",
            half.display()
        );
    }
    if args.resume {
        match latest_checkpoint(&checkpoints)? {
            Some(ckpt) => {
                sac = sac
                    .load(&ckpt)
                    .with_context(|| format!("loading checkpoint {}", ckpt.display()))?;
                sampled_steps = read_learner_state(&ckpt)?;
                resumed_from = Some(ckpt.display().to_string());
                eprintln!(
                    "learner: resumed from {} ({} updates)",
                    ckpt.display(),
                    sac.updates()
                );
            }
            None => eprintln!(
                "learner: no complete checkpoint in {}; starting fresh",
                checkpoints.display()
            ),
        }
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let metrics_path = dir.join("metrics.jsonl");
    let mut metrics = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&metrics_path)
        .with_context(|| format!("opening {}", metrics_path.display()))?;

    let (batch, crop_len) = (config.sampler.batch as usize, spec.crop_len(&config));
    // Sampled steps count every step of a crop, burn-in included.
    let steps_per_update = (batch * crop_len) as u64;
    let inserted_at_start = sampler.counters().committed_frames;
    let counters = {
        // A second read-only map of the store, for its counters while the first one samples.
        CropSampler::open(&args.dir, Some(&layout), 0)?
    };
    let mut prefetch = CropPrefetcher::spawn(sampler, CropBatch::new(&layout, batch, crop_len));
    let train_start = Instant::now();
    let mut throttled = Duration::ZERO;
    let mut window = (
        Instant::now(),
        sac.updates(),
        inserted_at_start,
        Duration::ZERO,
    );
    let mut last = SacStats::default();
    let mut last_checkpoint = sac.updates();
    loop {
        if stop.load(Ordering::Relaxed)
            || out_of_time()
            || (args.updates > 0 && sac.updates() >= args.updates)
        {
            break;
        }
        // Rate limit: sampled steps stay under max_sample_ratio × inserted steps.
        let inserted = counters.counters().committed_frames;
        if (sampled_steps + steps_per_update) as f64 > lc.max_sample_ratio * inserted as f64 {
            let t = Instant::now();
            std::thread::sleep(Duration::from_millis(5));
            throttled += t.elapsed();
            continue;
        }
        let crops = prefetch.next_batch()?;
        let transitions = spec.transitions(&crops, &layout, sac.device())?;
        prefetch.recycle(crops);
        last = sac.update(&transitions);
        sampled_steps += steps_per_update;
        let updates = sac.updates();
        if updates.is_multiple_of(lc.metrics_every) {
            let now = Instant::now();
            let secs = now.duration_since(window.0).as_secs_f64().max(1e-9);
            let waited = prefetch.waited() + throttled;
            let line = serde_json::json!({
                "updates": updates,
                "seconds": train_start.elapsed().as_secs_f64(),
                "critic_loss": last.critic_loss,
                "actor_loss": last.actor_loss,
                "alpha_loss": last.alpha_loss,
                "alpha": last.alpha,
                "entropy": last.entropy,
                "q_mean": last.q_mean,
                "updates_per_s": (updates - window.1) as f64 / secs,
                "sampled_steps_per_s": (updates - window.1) as f64 * steps_per_update as f64 / secs,
                "inserted_steps_per_s": inserted.saturating_sub(window.2) as f64 / secs,
                "wait_fraction": (waited - window.3).as_secs_f64() / secs,
                "sampled_steps": sampled_steps,
                "inserted_steps": inserted,
            });
            writeln!(metrics, "{line}")
                .with_context(|| format!("writing {}", metrics_path.display()))?;
            eprintln!(
                "learner: {updates} updates | {:.2} updates/s | {:.0} sampled, {:.0} inserted steps/s | waiting {:.0} % | critic {:.3} | alpha {:.3} | entropy {:.2}",
                line["updates_per_s"].as_f64().unwrap_or(0.0),
                line["sampled_steps_per_s"].as_f64().unwrap_or(0.0),
                line["inserted_steps_per_s"].as_f64().unwrap_or(0.0),
                100.0 * line["wait_fraction"].as_f64().unwrap_or(0.0),
                last.critic_loss,
                last.alpha,
                last.entropy
            );
            window = (now, updates, inserted, waited);
        }
        if updates.is_multiple_of(lc.publish_every) {
            let blob = policy_to_bytes(&sac.policy())?;
            weights.publish(updates, &blob)?;
        }
        if updates - last_checkpoint >= lc.checkpoint_every {
            checkpoint(&sac, &checkpoints, lc.keep_checkpoints, sampled_steps)?;
            last_checkpoint = updates;
        }
    }
    if sac.updates() > last_checkpoint {
        checkpoint(&sac, &checkpoints, lc.keep_checkpoints, sampled_steps)?;
    }
    let summary = serde_json::json!({
        "updates": sac.updates(),
        "resumed_from": resumed_from,
        "sampled_steps": sampled_steps,
        "seconds": started.elapsed().as_secs_f64(),
        "last_update": last,
    });
    println!("{summary}");
    Ok(())
}

/// Writes a checkpoint of `sac` and the learner's counters.
fn checkpoint(
    sac: &Sac<NavEncoder>,
    root: &Path,
    keep: usize,
    sampled_steps: u64,
) -> anyhow::Result<()> {
    let dst = write_checkpoint(root, sac.updates(), keep, |tmp| {
        sac.save(tmp)?;
        let state = serde_json::json!({ "sampled_steps": sampled_steps });
        std::fs::write(tmp.join("learner.json"), state.to_string()).map_err(|source| {
            sacnav_learner::CheckpointError::Io {
                path: tmp.join("learner.json"),
                source,
            }
        })
    })?;
    eprintln!("learner: checkpoint {}", dst.display());
    Ok(())
}

/// The sampled-step count stored with a checkpoint.
fn read_learner_state(ckpt: &Path) -> anyhow::Result<u64> {
    let path = ckpt.join("learner.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    v["sampled_steps"]
        .as_u64()
        .with_context(|| format!("{} has no sampled_steps", path.display()))
}
