//! One benchmark run: every hop measured in turn, memcpy at the start, middle and end.

use std::path::{Path, PathBuf};

use sacnav_shared::Config;

use super::bridge::bridge_run;
use super::ingest::{clean, fill_store, ingest_run};
use super::learner::learner_bench;
use super::machine::{last_level_cache_bytes, memcpy_gbps};
use super::peer::peer_bench;
use super::python_figures::python_bench;
use super::render::{CollectorRuns, render_throughput};
use super::replay_peers::{REPLAY_PEER_CAPACITIES, ReplayPeerInterpreters, replay_peers_bench};
use super::report::{
    BenchReport, CachedSampleFigures, DiskIngestFigures, IngestFigures, PublishFigures, Ratios,
    SampleFigures, SampleWorkerFigures, Targets,
};
use super::sample::run_sample_worker;
use super::sim_figures::{home_generation, sim_throughput};
use super::socket::socket_baseline;

/// How long and how much a run measures.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchOptions {
    /// Frames of each replay ingest with 1, 2 and 4 collectors, over all its collectors.
    pub ingest_frames: u64,
    /// Frames each collector sends in the other runs (ingest to the run directory, the
    /// bridge, the socket baseline).
    pub frames: u64,
    /// Seconds of each sampling run.
    pub sample_seconds: f64,
    /// A Python interpreter with PyTorch: times the peer of the learner's update
    /// (`learner_peer`) in the same run.
    pub peer: Option<PathBuf>,
    /// A Python interpreter with the sacnav package: measures `python_env`,
    /// `python_publish` and `python_sample` in the same run.
    pub python: Option<PathBuf>,
    /// The replay peers' interpreters: measures `replay_peers` in the same run.
    pub replay_peers: Option<ReplayPeerInterpreters>,
}

/// Measures everything with run directories under `base`.
pub fn measure_all(opts: &BenchOptions, base: &Path) -> anyhow::Result<BenchReport> {
    let config = Config::load(None)?;
    let layout = config.layout.clone();
    let frame_bytes = layout.frame_bytes();
    eprintln!("frame layout: {layout}");

    // memcpy is measured at the start, in the middle and at the end; the ratios use the
    // median, so a shared machine's swings between phases count less.
    let capacity = config.total_slots() as usize * frame_bytes;
    let mut memcpy_samples = vec![memcpy_gbps(frame_bytes, capacity)];
    eprintln!(
        "memcpy (frame-sized copies into {} MiB): {:.2} GB/s",
        capacity >> 20,
        memcpy_samples[0]
    );

    let mut ingest = Vec::new();
    let mut publish = None;
    for n in [1u32, 2, 4] {
        let per_collector = (opts.ingest_frames / u64::from(n)).max(1);
        let r = ingest_run(&base.join(format!("ingest-{n}")), n, per_collector, None)?;
        eprintln!(
            "ingest, {n} collector(s): {:.0} frames/s, {:.2} GB/s, lost {}",
            r.frames_per_s, r.gbps, r.lost
        );
        if n == 1 {
            publish = Some(PublishFigures {
                frames_per_s: r.publish_fps,
                gbps: r.publish_fps * frame_bytes as f64 / 1e9,
            });
        }
        ingest.push(IngestFigures {
            collectors: n,
            frames_per_s: r.frames_per_s,
            gbps: r.gbps,
            lost: r.lost,
            invalid: r.invalid,
        });
    }
    let publish = publish.unwrap_or(PublishFigures {
        frames_per_s: f64::NAN,
        gbps: f64::NAN,
    });
    let disk_dir = base.join("ingest-disk");
    let disk_cfg = disk_dir.with_extension("toml");
    std::fs::write(&disk_cfg, "[replay]\nstorage = \"dir\"\n")?;
    let disk = ingest_run(&disk_dir, 2, opts.frames, Some(&disk_cfg))?;
    eprintln!(
        "ingest to the run directory's file system, 2 collectors: {:.2} GB/s",
        disk.gbps
    );
    let mut bridge = bridge_run(base, opts.frames)?;
    bridge.vs_direct_ingest =
        bridge.frames_per_s / ingest.first().map_or(f64::NAN, |r| r.frames_per_s);
    eprintln!(
        "bridge (export → zenoh on loopback TCP → import → replay), 1 collector: {:.0} frames/s, {:.2} GB/s, lost {}, {:.2} × direct ingest",
        bridge.frames_per_s, bridge.gbps, bridge.lost, bridge.vs_direct_ingest
    );

    memcpy_samples.push(memcpy_gbps(frame_bytes, capacity));
    // Sampling from another process: a small store (larger than the last-level cache, so the
    // comparison measures the sampler and not the cache), one 10× larger, and for reference
    // one that fits in the cache. Each is filled directly through the store's writer.
    let llc = last_level_cache_bytes().unwrap_or(32 << 20);
    let small_frames = (llc + llc / 4).div_ceil(frame_bytes as u64).max(2048);
    let large_frames = 10 * small_frames;
    let cached_frames = (llc / 4 / frame_bytes as u64).clamp(256, 2048);
    let (batch, crop_len) = (
        config.sampler.batch as usize,
        config.sampler.crop_len as usize,
    );
    let measure = |name: &str, frames: u64| -> anyhow::Result<SampleWorkerFigures> {
        let dir = fill_store(&base.join(name), frames)?;
        let figures = run_sample_worker(&dir, batch, crop_len, opts.sample_seconds)?;
        clean(&dir);
        Ok(figures)
    };
    let s_cached = measure("sample-cached", cached_frames)?;
    let s_small = measure("sample-small", small_frames)?;
    let s_large = measure("sample-large", large_frames)?;
    // SAC updates of the learner's presets (B × T from the sampler config) on crops of a
    // filled store, sampled ahead on a thread: `small` (the CPU preset) and `paper` (the GPU
    // preset; on a CPU only a couple of its updates are timed, for scale).
    let learner_dir = fill_store(&base.join("learner"), small_frames)?;
    let learner = learner_bench(&learner_dir, "small", 6, batch, crop_len);
    let learner_paper = match learner {
        Ok(_) => learner_bench(&learner_dir, "paper", 2, batch, crop_len).map(Some),
        Err(_) => Ok(None),
    };
    clean(&learner_dir);
    let (learner, learner_paper) = (learner?, learner_paper?);
    eprintln!("learner, paper preset: {learner_paper:?}");
    eprintln!("learner: {learner:?}");
    let learner_peer = match &opts.peer {
        Some(python) => Some(peer_bench(python, &learner)?),
        None => None,
    };
    eprintln!("learner peer: {learner_peer:?}");
    let sample = SampleFigures {
        batch,
        crop_len,
        crops_per_s: s_large.crops_per_s,
        gbps: s_large.gbps,
        ms_per_batch_small: s_small.ms_per_batch,
        ms_per_batch_large: s_large.ms_per_batch,
        frames_small: small_frames,
        frames_large: large_frames,
        last_level_cache_bytes: llc,
        cached: CachedSampleFigures {
            frames: cached_frames,
            ms_per_batch: s_cached.ms_per_batch,
            gbps: s_cached.gbps,
        },
        torn_retries: s_large.torn + s_small.torn,
    };
    eprintln!("sampling: {sample:?}");

    let home = home_generation(&config.home);
    eprintln!("home generation: {home:?}");
    let (render, collectors) = render_throughput(base)?;
    eprintln!("render: {render:?}, collectors: {collectors:?}");
    let CollectorRuns {
        random: collector,
        learned: collector_learned,
        learned_paper: collector_learned_paper,
    } = collectors;
    let sim = sim_throughput(&config, &home);
    eprintln!("simulator: {sim:?}");
    let python = match &opts.python {
        Some(interpreter) => Some(python_bench(interpreter, base)?),
        None => None,
    };
    eprintln!("python: {python:?}");
    let replay_peers = match &opts.replay_peers {
        Some(peers) => Some(replay_peers_bench(
            peers,
            &base.join("replay-peers"),
            &REPLAY_PEER_CAPACITIES,
        )?),
        None => None,
    };
    if let Some(r) = &replay_peers {
        r.print_table();
    }
    let socket = socket_baseline(base, &layout, opts.frames)?;
    eprintln!("socket + postcard baseline: {socket:?}");
    memcpy_samples.push(memcpy_gbps(frame_bytes, capacity));
    let mut sorted = memcpy_samples.clone();
    sorted.sort_by(f64::total_cmp);
    let memcpy = sorted[1];

    let best_ingest = ingest
        .iter()
        .filter(|r| r.collectors >= 2)
        .map(|r| r.gbps)
        .fold(0.0, f64::max);
    let zero_copy_fps = ingest.first().map_or(f64::NAN, |r| r.frames_per_s);
    let lost: u64 = ingest.iter().map(|r| r.lost).sum();
    let ratios = Ratios {
        ingest_vs_memcpy: best_ingest / memcpy,
        ingest_1_vs_memcpy: ingest.first().map_or(f64::NAN, |r| r.gbps) / memcpy,
        bridge_vs_direct_ingest: bridge.vs_direct_ingest,
        sample_vs_memcpy: sample.gbps / memcpy,
        large_vs_small_ms_per_batch: sample.ms_per_batch_large / sample.ms_per_batch_small,
        zero_copy_vs_socket_frames: zero_copy_fps / socket.frames_per_s,
    };
    let targets = Targets {
        ingest_at_least_0_5_memcpy_no_loss: ratios.ingest_vs_memcpy >= 0.5 && lost == 0,
        ingest_1_collector_at_least_0_6_memcpy: ratios.ingest_1_vs_memcpy >= 0.6,
        bridge_at_least_10000_frames_no_loss: bridge.frames_per_s >= 10_000.0
            && bridge.lost == 0
            && bridge.invalid == 0,
        sample_at_least_0_7_memcpy: ratios.sample_vs_memcpy >= 0.7,
        large_batch_within_1_25_small: ratios.large_vs_small_ms_per_batch <= 1.25,
        zero_copy_at_least_3x_socket: ratios.zero_copy_vs_socket_frames >= 3.0,
        render_at_least_1500_steps_one_core: render.batched_steps_per_s_one_thread >= 1500.0,
        collector_at_least_1134_steps_one_core: collector.steps_per_s >= 1134.0,
        collector_learned_at_least_0_5_random: collector_learned.vs_random >= 0.5,
        learner_small_update_under_0_3_s: learner.ms_per_update < 300.0,
        learner_wait_under_5_percent: learner.wait_fraction < 0.05,
        // The paper preset's goal is for a GPU: more experience steps consumed per second
        // than the paper's 8 GPUs (1,134/s). On a CPU the figure is reported, not judged.
        learner_paper_over_1134_sampled_steps_per_s: learner_paper
            .as_ref()
            .filter(|p| p.device != "flex")
            .map(|p| p.sampled_steps_per_s > 1134.0),
        learner_within_1_5x_pytorch: learner_peer.as_ref().map(|p| p.burn_vs_peer <= 1.5),
        python_env_at_least_0_9_rust: python.as_ref().map(|p| p.env.vs_rust >= 0.9),
        python_sample_at_least_0_9_rust: python.as_ref().map(|p| p.sample.vs_rust >= 0.9),
        replay_at_least_3x_torchrl: replay_peers.as_ref().map(|r| r.beats("torchrl", 3.0)),
        replay_ahead_of_reverb: replay_peers.as_ref().map(|r| r.beats("reverb", 1.0)),
    };
    Ok(BenchReport {
        frame_bytes,
        layout: layout.describe(),
        memcpy_gbps: memcpy,
        memcpy_samples_gbps: memcpy_samples,
        publish,
        ingest,
        ingest_disk: DiskIngestFigures {
            collectors: 2,
            frames_per_s: disk.frames_per_s,
            gbps: disk.gbps,
            lost: disk.lost,
        },
        bridge,
        sample,
        socket_baseline: socket,
        home_generation: home,
        sim,
        learner,
        learner_paper,
        learner_peer,
        render,
        collector,
        collector_learned,
        collector_learned_paper,
        python_env: python.as_ref().map(|p| p.env.clone()),
        python_publish: python.as_ref().map(|p| p.publish.clone()),
        python_sample: python.map(|p| p.sample),
        replay_peers,
        ratios,
        targets_met: targets,
    })
}
