//! Timing SAC updates of a navigation network on crops from a store.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use sacnav_policy::NavNetSpec;
use sacnav_shared::CropBatch;
use sacnav_shared::{Config, NetPreset};
use sacnav_store::{CropSampler, SampleError, StoreOpenError};
use serde::Serialize;

use crate::crop_prefetcher::CropPrefetcher;
use crate::device::{DeviceError, choose_device};
use crate::nav_training::{NavBatchError, NavTraining};
use crate::sac::SacStats;

/// Why the updates could not be timed.
#[derive(Debug, thiserror::Error)]
pub enum UpdateBenchError {
    /// No timed update was asked for.
    #[error("--updates must be positive")]
    NoUpdates,
    /// The configured device cannot run here.
    #[error(transparent)]
    Device(#[from] DeviceError),
    /// The store could not be opened.
    #[error("opening the store of {dir}")]
    Store {
        /// The run directory.
        dir: PathBuf,
        /// Why.
        #[source]
        source: StoreOpenError,
    },
    /// The network cannot read this layout.
    #[error("{0}")]
    Layout(String),
    /// Crops could not be sampled.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// A batch could not be turned into transitions.
    #[error(transparent)]
    Batch(#[from] NavBatchError),
}

/// What `sacnav-learner bench` measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UpdateBenchReport {
    /// The network preset.
    pub preset: &'static str,
    /// The backend ("flex" or "wgpu").
    pub device: &'static str,
    /// The adapter or CPU behind it.
    pub adapter: String,
    /// Trained parameters.
    pub parameters: usize,
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop, burn-in included.
    pub crop_len: usize,
    /// Warm-up steps per crop.
    pub burn_in: usize,
    /// Timed updates.
    pub updates: usize,
    /// Median wall time of one update, sampling included.
    pub ms_per_update: f64,
    /// Median time of turning a batch into tensors.
    pub ms_inputs_per_update: f64,
    /// Median time of the SAC update alone (forward, backward, optimizer and Polyak steps),
    /// without making the tensors (the next batch is sampled on another thread meanwhile):
    /// the figure a peer framework is compared on.
    pub ms_update_only: f64,
    /// Timed updates over the timed wall time.
    pub updates_per_s: f64,
    /// Sampled steps per second.
    pub sampled_steps_per_s: f64,
    /// Fraction of the timed wall time spent waiting for batches.
    pub wait_fraction: f64,
    /// The last update's statistics.
    pub last_update: Option<SacStats>,
}

/// Times `updates` SAC updates (after two untimed ones) of `config`'s navigation network on
/// crops sampled ahead from the store of run directory `dir`.
pub fn bench_updates(
    dir: &Path,
    config: &Config,
    updates: usize,
) -> Result<UpdateBenchReport, UpdateBenchError> {
    if updates == 0 {
        return Err(UpdateBenchError::NoUpdates);
    }
    let lc = &config.learner;
    let chosen = choose_device(&lc.device)?;
    tracing::info!("networks on {chosen}");
    let sampler = CropSampler::open(dir, Some(&config.layout), 1).map_err(|source| {
        UpdateBenchError::Store {
            dir: dir.to_path_buf(),
            source,
        }
    })?;
    let layout = sampler.layout().clone();
    let (w, h) = layout.image_size();
    if lc.preset() == NetPreset::Small && w != h {
        return Err(UpdateBenchError::Layout(format!(
            "the small preset needs square images, the layout has {w}x{h}"
        )));
    }
    let spec = NavNetSpec::from_config(config);
    let (batch, crop_len) = (config.sampler.batch as usize, spec.crop_len(config));
    let mut sac = spec.sac(lc, &chosen.device, lc.seed);
    tracing::info!(
        "preset {} ({} parameters), {batch} crops of {crop_len} steps ({} burn-in)",
        lc.preset().name(),
        sac.num_params(),
        spec.burn_in
    );
    let mut prefetch = CropPrefetcher::spawn(sampler, CropBatch::new(&layout, batch, crop_len));
    let warmup = 2;
    let mut times = Vec::new();
    let mut input_ms = Vec::new();
    let mut update_ms = Vec::new();
    let mut started = Instant::now();
    let mut waited_before = Duration::ZERO;
    let mut last = None;
    for i in 0..warmup + updates {
        if i == warmup {
            started = Instant::now();
            waited_before = prefetch.waited();
        }
        let t = Instant::now();
        let crops = prefetch.next_batch()?;
        let t_input = Instant::now();
        let transitions = spec.transitions(&crops, &layout, sac.device())?;
        if i >= warmup {
            input_ms.push(t_input.elapsed().as_secs_f64() * 1e3);
        }
        prefetch.recycle(crops);
        let t_update = Instant::now();
        last = Some(sac.update(&transitions));
        if i >= warmup {
            update_ms.push(t_update.elapsed().as_secs_f64() * 1e3);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let total = started.elapsed().as_secs_f64();
    let waited = (prefetch.waited() - waited_before).as_secs_f64();
    times.sort_by(f64::total_cmp);
    input_ms.sort_by(f64::total_cmp);
    update_ms.sort_by(f64::total_cmp);
    Ok(UpdateBenchReport {
        preset: lc.preset().name(),
        device: chosen.backend,
        adapter: chosen.detail,
        parameters: sac.num_params(),
        batch,
        crop_len,
        burn_in: spec.burn_in,
        updates,
        ms_per_update: times[times.len() / 2],
        ms_inputs_per_update: input_ms[input_ms.len() / 2],
        ms_update_only: update_ms[update_ms.len() / 2],
        updates_per_s: updates as f64 / total,
        sampled_steps_per_s: (updates * batch * crop_len) as f64 / total,
        wait_fraction: waited / total,
        last_update: last,
    })
}
