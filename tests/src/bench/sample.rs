//! The crop sampler in another process: the worker and its parent side.

use std::path::Path;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use sacnav_shared::CropBatch;
use sacnav_store::CropSampler;

use super::report::SampleWorkerFigures;
use crate::Proc;

/// Runs this benchmark's `sample-worker` on the store of `dir` for `seconds`.
pub fn run_sample_worker(
    dir: &Path,
    batch: usize,
    crop_len: usize,
    seconds: f64,
) -> anyhow::Result<SampleWorkerFigures> {
    let exe = std::env::current_exe()?;
    let mut cmd = Process::new(exe);
    cmd.args(["sample-worker", "--dir"]).arg(dir).args([
        "--batch",
        &batch.to_string(),
        "--crop-len",
        &crop_len.to_string(),
        "--seconds",
        &seconds.to_string(),
    ]);
    let out =
        Proc::spawn("sampler", &mut cmd)?.wait_success(Duration::from_secs_f64(seconds + 120.0))?;
    Ok(serde_json::from_str(out.trim())?)
}

/// The worker: samples batches of `batch` crops of `crop_len` steps for `seconds`.
pub fn sample_worker(
    dir: &Path,
    batch: usize,
    crop_len: usize,
    seconds: f64,
) -> anyhow::Result<SampleWorkerFigures> {
    let mut sampler = CropSampler::open(dir, None, 7)?;
    let layout = sampler.layout().clone();
    let mut b = CropBatch::new(&layout, batch, crop_len);
    for _ in 0..5 {
        sampler.sample(&mut b)?;
    }
    let start = Instant::now();
    let mut batches = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        sampler.sample(&mut b)?;
        batches += 1;
    }
    let secs = start.elapsed().as_secs_f64();
    let crops = batches * batch as u64;
    let bytes = crops as f64 * crop_len as f64 * b.bytes_per_step() as f64;
    Ok(SampleWorkerFigures {
        batches,
        crops_per_s: crops as f64 / secs,
        gbps: bytes / secs / 1e9,
        ms_per_batch: secs * 1e3 / batches as f64,
        torn: sampler.stats().torn,
        live_frames: sampler.counters().live_frames,
    })
}
