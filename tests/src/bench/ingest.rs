//! Replay ingest with real collector processes, and stores filled directly for sampling.

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Duration;

use anyhow::{Context, bail};
use sacnav_shared::{Config, FrameHeader, SplitMix64, SyntheticFrames};
use sacnav_store::format::UnrollFlags;
use sacnav_store::{OpenUnroll, ShardStore};
use serde::Deserialize;

use crate::{Proc, bin, read_status, wait_for_status};

/// What one ingest run measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IngestRun {
    /// Frames stored per second, first to last frame.
    pub frames_per_s: f64,
    /// Bytes stored per second, GB/s.
    pub gbps: f64,
    /// Mean publish rate of one collector.
    pub publish_fps: f64,
    /// Frames sent but not stored.
    pub lost: u64,
    /// Frames refused.
    pub invalid: u64,
}

/// The part of a collector's summary the benchmark reads.
#[derive(Debug, Deserialize)]
pub(super) struct CollectorOutput {
    /// Frames delivered.
    pub frames: u64,
    /// Frames delivered per second.
    pub frames_per_s: f64,
    /// The weights version each environment acted with at the end (learned policies).
    #[serde(default)]
    pub policy_versions: Vec<u64>,
}

/// Removes the shards and shared memory of run directory `dir`.
pub fn clean(dir: &Path) {
    let _ = Process::new(bin("sacnav-replay"))
        .args(["clean", "--dir"])
        .arg(dir)
        .status();
}

/// Runs a replay and `n` collectors sending `frames` each as fast as they can.
pub fn ingest_run(
    dir: &Path,
    n: u32,
    frames: u64,
    config: Option<&Path>,
) -> anyhow::Result<IngestRun> {
    clean(dir);
    std::fs::create_dir_all(dir)?;
    let mut cmd = Process::new(bin("sacnav-replay"));
    cmd.args(["run", "--dir"]).arg(dir);
    if let Some(c) = config {
        cmd.arg("--config").arg(c);
    }
    let mut replay = Proc::spawn("replay", &mut cmd)?;
    wait_for_status(dir, Duration::from_secs(60), |_| true).context("replay did not start")?;
    let mut collectors = Vec::new();
    for id in 0..n {
        let mut c = Process::new(bin("sacnav-collector"));
        c.arg("--dir")
            .arg(dir)
            .args(["--id", &id.to_string(), "--frames", &frames.to_string()]);
        if let Some(cfg) = config {
            c.arg("--config").arg(cfg);
        }
        collectors.push(Proc::spawn("collector", &mut c)?);
    }
    let mut sent = 0;
    let mut publish_fps = 0.0;
    for c in &mut collectors {
        let out = c.wait_success(Duration::from_secs(600))?;
        let summary: CollectorOutput = serde_json::from_str(out.trim())?;
        sent += summary.frames;
        publish_fps += summary.frames_per_s;
    }
    let status = wait_for_status(dir, Duration::from_secs(30), |s| {
        s["frames"].as_u64() >= Some(sent)
    })
    .or_else(|| read_status(dir))
    .context("no replay status")?;
    replay.stop(Duration::from_secs(20));
    let stored = status["frames"].as_u64().unwrap_or(0);
    let secs = (status["last_frame_unix_ns"].as_u64().unwrap_or(0) as f64
        - status["first_frame_unix_ns"].as_u64().unwrap_or(0) as f64)
        / 1e9;
    if secs <= 0.0 {
        bail!("replay stored no frames in {}", dir.display());
    }
    Ok(IngestRun {
        frames_per_s: stored as f64 / secs,
        gbps: status["bytes"].as_f64().unwrap_or(0.0) / secs / 1e9,
        publish_fps: publish_fps / f64::from(n),
        lost: sent.saturating_sub(stored),
        invalid: status["invalid"].as_u64().unwrap_or(0),
    })
}

/// Fills a store of exactly `frames` slots with synthetic unrolls of 20..=100 steps.
pub fn fill_store(dir: &Path, frames: u64) -> anyhow::Result<PathBuf> {
    clean(dir);
    std::fs::create_dir_all(dir)?;
    let base = Config::load(None)?;
    let mib = (frames * base.layout.frame_bytes() as u64).div_ceil(1 << 20) + 1;
    let text = format!("[replay]\nshard_count = 1\ncapacity_mib = {mib}\nmax_collectors = 1\n");
    let config = Config::from_toml(&text, "bench")?;
    let (mut store, _) = ShardStore::open(dir, &config)?;
    let layout = config.layout.clone();
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let mut rng = SplitMix64::new(1);
    let mut episode = 0;
    let synth = SyntheticFrames::new(&layout);
    while store.counters().live_frames + 100 <= store.total_slots()
        && store.counters().evicted_unrolls == 0
    {
        let len = 20 + rng.below(81) as u32;
        let mut unroll = OpenUnroll::new(0, episode, 0);
        for step in 0..len {
            let mut h = FrameHeader::default();
            synth.write(0, episode, step, len, &mut h, body);
            store.push_frame(&mut unroll, &h, body)?;
        }
        store.commit(unroll, UnrollFlags::EPISODE_END);
        episode += 1;
    }
    Ok(dir.to_path_buf())
}
