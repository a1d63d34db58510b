//! Training on a live replay: wait for the store, sample crops ahead, update SAC under the
//! sample/insert cap, write metrics, publish the actor, checkpoint.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sacnav_policy::{NavEncoder, NavNetSpec, NavPolicyError, policy_to_bytes};
use sacnav_shared::{
    CheckpointError, Config, CountFile, CountFileError, CropBatch, EventFile, EventFileError,
    NetPreset, RunDir, RunIpc, RunIpcError, SampleRateLimit, WeightsPublishError, WeightsPublisher,
    latest_checkpoint, newest_intact_checkpoint, remove_incomplete, write_checkpoint,
};
use sacnav_store::{CropSampler, SampleError, StoreCounterView, StoreOpenError};

use crate::crop_prefetcher::CropPrefetcher;
use crate::device::{DeviceError, choose_device};
use crate::learner_start::LearnerStart;
use crate::nav_training::{NavBatchError, NavTraining};
use crate::sac::{Sac, SacStats};
use crate::train_metrics::{TrainMetrics, TrainSummary};

/// Why training stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The configured device cannot run here.
    #[error(transparent)]
    Device(#[from] DeviceError),
    /// The network cannot read this layout.
    #[error("{0}")]
    Layout(String),
    /// The store could not be opened.
    #[error("opening the store of {dir}")]
    Store {
        /// The run directory.
        dir: PathBuf,
        /// Why.
        #[source]
        source: StoreOpenError,
    },
    /// Crops could not be sampled.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// The count of sampled steps the collectors pace themselves by could not be set up.
    #[error(transparent)]
    SampleCounter(#[from] CountFileError),
    /// A batch could not be turned into transitions.
    #[error(transparent)]
    Batch(#[from] NavBatchError),
    /// The run's iceoryx2 resources could not be set up.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The actor could not be published.
    #[error(transparent)]
    Publish(#[from] WeightsPublishError),
    /// The actor could not be serialised.
    #[error(transparent)]
    Policy(#[from] NavPolicyError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// `--resume` found checkpoints, every one of them damaged.
    #[error(
        "every one of the {damaged} checkpoints in {dir} is damaged (see the lines above); move them away to start afresh"
    )]
    NoIntactCheckpoint {
        /// The checkpoint directory.
        dir: PathBuf,
        /// Checkpoints found.
        damaged: usize,
    },
    /// The TensorBoard event file could not be opened or written.
    #[error(transparent)]
    Events(#[from] EventFileError),
    /// A file of the learner could not be written.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// How long and from where a training run goes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainRun {
    /// The run directory shared with the replay.
    pub dir: RunDir,
    /// Continue from the newest complete checkpoint.
    pub resume: bool,
    /// Stop after this many updates in total (0: no limit).
    pub updates: u64,
    /// Stop once the replay has stored this many environment steps in all (0: no limit).
    pub env_steps: u64,
    /// Stop after this many seconds (0: no limit).
    pub seconds: f64,
}

impl TrainRun {
    /// Trains `config`'s network on the run's replay until `stop`, the update limit, the
    /// environment-step limit or the time limit. `None` when stopped before training started.
    pub fn train(
        &self,
        config: &Config,
        stop: &AtomicBool,
    ) -> Result<Option<TrainSummary>, TrainError> {
        let lc = &config.learner;
        let chosen = choose_device(&lc.device)?;
        tracing::info!("networks on {chosen}");
        let started = Instant::now();
        let deadline =
            (self.seconds > 0.0).then(|| started + Duration::from_secs_f64(self.seconds));
        let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
        let root = self.dir.root();

        // The store, once the replay made it, and enough steps in it.
        let sampler = loop {
            match CropSampler::open(root, Some(&config.layout), lc.seed ^ 0x5A3B) {
                Ok(s) => break s.with_starts(config.sampler.crop_starts(), lc.burn_in as u32),
                Err(e) => {
                    if stop.load(Ordering::Relaxed) || out_of_time() {
                        tracing::warn!("stopped while waiting for a replay store ({e})");
                        return Ok(None);
                    }
                    std::thread::sleep(Duration::from_millis(200));
                }
            }
        };
        let mut announced = false;
        while sampler.counters().committed_frames < lc.min_stored_steps {
            if !announced {
                tracing::info!(
                    "waiting for {} stored steps (learner.min_stored_steps)",
                    lc.min_stored_steps
                );
                announced = true;
            }
            if stop.load(Ordering::Relaxed) || out_of_time() {
                tracing::info!("stopped before training started");
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(100));
        }

        let layout = config.layout.clone();
        let (w, h) = layout.image_size();
        if lc.preset() == NetPreset::Small && (lc.rgb() || lc.depth() || lc.mask()) && w != h {
            return Err(TrainError::Layout(format!(
                "the small preset needs square images, the layout has {w}x{h}"
            )));
        }
        let spec = NavNetSpec::from_config(config);
        let run_ipc = RunIpc::for_dir(root)?;
        let mut weights = WeightsPublisher::connect(&run_ipc, spec.hash(config))?;
        let mut sac: Sac<NavEncoder> = spec.sac(lc, &chosen.device, lc.seed);
        tracing::info!(
            "preset {} ({} parameters), crops of {} steps ({} burn-in)",
            lc.preset().name(),
            sac.num_params(),
            spec.crop_len(config),
            spec.burn_in
        );
        let checkpoints = self.dir.checkpoints();
        let mut sampled_steps = 0u64;
        let mut resumed_from = None;
        for half in remove_incomplete(&checkpoints)? {
            tracing::warn!("removed the half-written checkpoint {}", half.display());
        }
        if self.resume {
            match resume_point(&checkpoints)? {
                Some(ckpt) => {
                    sac = sac.load(&ckpt)?;
                    sampled_steps = read_learner_state(&ckpt)?;
                    resumed_from = Some(ckpt.display().to_string());
                    tracing::info!(
                        "resumed from {} ({} updates)",
                        ckpt.display(),
                        sac.updates()
                    );
                }
                None => tracing::info!(
                    "no complete checkpoint in {}; starting fresh",
                    checkpoints.display()
                ),
            }
        }
        let learner_dir = self.dir.learner();
        std::fs::create_dir_all(&learner_dir).map_err(io(&learner_dir))?;
        let starts = self.dir.learner_starts();
        LearnerStart {
            pid: std::process::id(),
            updates: sac.updates(),
            sampled_steps,
            resumed_from: resumed_from.as_ref().map(PathBuf::from),
        }
        .append_to(&starts)
        .map_err(io(&starts))?;
        let metrics_path = self.dir.metrics_file();
        let mut metrics = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&metrics_path)
            .map_err(io(&metrics_path))?;
        let mut events = EventFile::open(&self.dir.learner_events())?;

        let (batch, crop_len) = (config.sampler.batch as usize, spec.crop_len(config));
        // Sampled steps count every step of a crop, burn-in included.
        let steps_per_update = (batch * crop_len) as u64;
        let inserted_at_start = sampler.counters().committed_frames;
        // The store's counters, read while the sampler's thread samples.
        let counters = StoreCounterView::open(root).map_err(|source| TrainError::Store {
            dir: root.to_path_buf(),
            source,
        })?;
        // The collectors read this count to hold learner.sample_ratio.
        let sample_counter = CountFile::create(&self.dir.sample_counter(), sampled_steps)?;
        let limit = SampleRateLimit::of(config);
        let band = SampleRateLimit::of_learner(lc);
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
        // The update count of the last checkpoint written, and of the last one tried.
        let mut last_checkpoint = sac.updates();
        let mut last_try = last_checkpoint;
        loop {
            let inserted = counters.counters().committed_frames;
            if stop.load(Ordering::Relaxed)
                || out_of_time()
                || (self.updates > 0 && sac.updates() >= self.updates)
                || (self.env_steps > 0 && inserted >= self.env_steps)
            {
                break;
            }
            // Rate limit: sampled steps stay under max_sample_ratio × inserted steps, and
            // inside the band of learner.sample_ratio when one is set.
            let capped =
                (sampled_steps + steps_per_update) as f64 > lc.max_sample_ratio * inserted as f64;
            let ahead = limit
                .is_some_and(|l| !l.learner_may_sample(sampled_steps, steps_per_update, inserted));
            if capped || ahead {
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
            sample_counter.set(sampled_steps);
            let updates = sac.updates();
            if updates.is_multiple_of(lc.metrics_every) {
                let now = Instant::now();
                let secs = now.duration_since(window.0).as_secs_f64().max(1e-9);
                let waited = prefetch.waited() + throttled;
                let line = TrainMetrics {
                    updates,
                    seconds: train_start.elapsed().as_secs_f64(),
                    critic_loss: last.critic_loss,
                    actor_loss: last.actor_loss,
                    alpha_loss: last.alpha_loss,
                    alpha: last.alpha,
                    entropy: last.entropy,
                    q_mean: last.q_mean,
                    updates_per_s: (updates - window.1) as f64 / secs,
                    sampled_steps_per_s: (updates - window.1) as f64 * steps_per_update as f64
                        / secs,
                    inserted_steps_per_s: inserted.saturating_sub(window.2) as f64 / secs,
                    wait_fraction: (waited - window.3).as_secs_f64() / secs,
                    sampled_steps,
                    inserted_steps: inserted,
                    sample_ratio: band.held(sampled_steps, inserted),
                };
                let json = serde_json::to_string(&line).unwrap_or_default();
                writeln!(metrics, "{json}").map_err(io(&metrics_path))?;
                events.write_scalars(updates, &line.scalars())?;
                tracing::info!("{}", line.progress_line());
                window = (now, updates, inserted, waited);
            }
            if updates.is_multiple_of(lc.publish_every) {
                let blob = policy_to_bytes(&sac.policy())?;
                weights.publish(updates, &blob)?;
            }
            if updates - last_try >= lc.checkpoint_every {
                // A checkpoint that cannot be written (a full disk, say) is reported and tried
                // again at the next interval; training goes on.
                match checkpoint(&sac, &checkpoints, lc.keep_checkpoints, sampled_steps) {
                    Ok(()) => last_checkpoint = updates,
                    Err(e) => report_failed_checkpoint(&e, &checkpoints),
                }
                last_try = updates;
            }
        }
        if sac.updates() > last_checkpoint
            && let Err(e) = checkpoint(&sac, &checkpoints, lc.keep_checkpoints, sampled_steps)
        {
            report_failed_checkpoint(&e, &checkpoints);
            return Err(e.into());
        }
        Ok(Some(TrainSummary {
            updates: sac.updates(),
            resumed_from,
            sampled_steps,
            seconds: started.elapsed().as_secs_f64(),
            last_update: last,
        }))
    }
}

/// The checkpoint to resume from: the newest intact one in `root`; damaged ones are reported
/// and passed over. `None` when there is no checkpoint at all.
fn resume_point(root: &Path) -> Result<Option<PathBuf>, TrainError> {
    let found = newest_intact_checkpoint(root)?;
    for (ckpt, e) in &found.passed_over {
        tracing::warn!("not resuming from {}: {e}", ckpt.display());
    }
    match found.newest {
        None if !found.passed_over.is_empty() => Err(TrainError::NoIntactCheckpoint {
            dir: root.to_path_buf(),
            damaged: found.passed_over.len(),
        }),
        newest => Ok(newest),
    }
}

/// Says that a checkpoint could not be written, and which one a restart would resume from.
fn report_failed_checkpoint(e: &CheckpointError, root: &Path) {
    let newest = latest_checkpoint(root).ok().flatten();
    match newest {
        Some(n) => tracing::error!(
            "writing a checkpoint failed ({e}); the newest complete checkpoint, {}, is intact",
            n.display()
        ),
        None => tracing::error!(
            "writing a checkpoint failed ({e}); there is no complete checkpoint yet"
        ),
    }
}

/// The counters of the training loop kept with each checkpoint.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct LearnerState {
    sampled_steps: u64,
}

/// Writes a checkpoint of `sac` and the learner's counters.
fn checkpoint(
    sac: &Sac<NavEncoder>,
    root: &Path,
    keep: usize,
    sampled_steps: u64,
) -> Result<(), CheckpointError> {
    let dst = write_checkpoint(root, sac.updates(), keep, |tmp| {
        sac.save(tmp)?;
        let path = sacnav_shared::CheckpointDir::new(tmp).learner_state();
        let state = serde_json::to_string(&LearnerState { sampled_steps }).unwrap_or_default();
        std::fs::write(&path, state).map_err(|source| CheckpointError::Io { path, source })
    })?;
    tracing::info!("checkpoint {}", dst.display());
    Ok(())
}

/// The sampled-step count stored with a checkpoint.
fn read_learner_state(ckpt: &Path) -> Result<u64, CheckpointError> {
    let path = sacnav_shared::CheckpointDir::new(ckpt).learner_state();
    let text = std::fs::read_to_string(&path).map_err(|source| CheckpointError::Io {
        path: path.clone(),
        source,
    })?;
    let state: LearnerState = serde_json::from_str(&text).map_err(|e| CheckpointError::State {
        path,
        message: e.to_string(),
    })?;
    Ok(state.sampled_steps)
}
