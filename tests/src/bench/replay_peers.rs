//! sacnav's replay beside the replays researchers use today (`sacnav-bench replay-peers`,
//! and key `replay_peers` of a run with `--peers`): TorchRL's `ReplayBuffer` over a
//! `LazyMemmapStorage` with a `SliceSampler(slice_len=20)` (`tests/peer/replay_peers.py`)
//! and a Reverb server (`tests/peer/reverb_peer.py`), each holding frames of the same
//! modalities and bytes. For each capacity: inserts per second from one and from two writer
//! processes, crops (B = 32, T = 20) per second from a reader process, and the memory the
//! frames take, each beside sacnav's ingest (synthetic collectors into a replay of that
//! capacity) and its crop sampler on the store they filled, in the same run.

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Duration;

use anyhow::Context;
use sacnav_shared::{Config, RunDir};
use serde::{Deserialize, Serialize};

use super::ingest::{clean, ingest_run};
use super::sample::run_sample_worker;
use crate::Proc;

/// Frames held by each comparison (the 30 k and 300 k).
pub const REPLAY_PEER_CAPACITIES: [u64; 2] = [30_000, 300_000];
/// Writer processes of each insert run.
const WRITERS: [u32; 2] = [1, 2];
/// Crops per batch and steps per crop.
const CROPS: (usize, usize) = (32, 20);
/// Seconds of each sampling run.
const SAMPLE_SECONDS: f64 = 3.0;

/// The interpreters of the peers (each in its own environment, see `scripts/env.sh`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplayPeerInterpreters {
    /// Python with TorchRL (target/peer-env).
    pub torchrl: Option<PathBuf>,
    /// Python with dm-reverb and TensorFlow (target/peer-reverb-env).
    pub reverb: Option<PathBuf>,
}

/// One replay at one capacity with some writers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayPeerRow {
    /// "sacnav", "torchrl" or "reverb".
    pub replay: String,
    /// Frames it holds.
    pub capacity: u64,
    /// Writer processes (sacnav: collectors).
    pub writers: u32,
    /// Frames stored per second.
    pub inserts_per_s: f64,
    /// The same in GB/s of frame bytes.
    pub gbps: f64,
    /// Crops per second from a reader process on what they stored.
    pub crops_per_s: f64,
    /// Bytes the stored frames take (sacnav: its shards; TorchRL: its memory-mapped files;
    /// Reverb: the server process's peak resident memory).
    pub memory_bytes: u64,
}

/// sacnav over a peer at one capacity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayPeerRatio {
    /// The peer.
    pub peer: String,
    /// Frames held.
    pub capacity: u64,
    /// sacnav's inserts over the peer's, one writer each.
    pub ingest_1_writer: f64,
    /// The same with two writers each.
    pub ingest_2_writers: f64,
    /// sacnav's crops per second over the peer's (after the one-writer runs).
    pub sample: f64,
}

/// Every row and ratio of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayPeersFigures {
    /// Bytes of one frame, the same for every replay.
    pub frame_bytes: usize,
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop.
    pub crop_len: usize,
    /// Every measurement.
    pub rows: Vec<ReplayPeerRow>,
    /// sacnav over each peer.
    pub ratios: Vec<ReplayPeerRatio>,
}

/// The peer programs, next to this crate's sources.
fn peer_program(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("peer")
        .join(name)
}

#[derive(Debug, Deserialize)]
struct PeerOutput {
    frames_per_s: f64,
    gbps: f64,
    crops_per_s: f64,
    #[serde(default)]
    storage_disk_bytes: Option<u64>,
    #[serde(default)]
    server_max_rss_kib: Option<u64>,
}

/// Bytes of the files under `dir`, following the run directory's `shards` link.
fn bytes_under(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|e| match e.metadata() {
            Ok(m) if m.is_dir() => bytes_under(&e.path()),
            Ok(m) => m.len(),
            Err(_) => 0,
        })
        .sum()
}

/// sacnav at `capacity` frames: ingest from 1 and 2 synthetic collectors, crops from the
/// store each of them filled.
fn sacnav_rows(base: &Path, capacity: u64) -> anyhow::Result<Vec<ReplayPeerRow>> {
    let default = Config::load(None)?;
    let slot = default.layout.frame_bytes() as u64;
    let shards = u64::from(default.replay.shard_count);
    let mib = (capacity * slot).div_ceil(1 << 20) + shards;
    let cfg = base.join(format!("sacnav-{capacity}.toml"));
    // Two collectors at most, so that a small store is allowed (it must hold two unrolls of
    // each collector).
    std::fs::write(
        &cfg,
        format!("[replay]\ncapacity_mib = {mib}\nmax_collectors = 2\n"),
    )?;
    let mut rows = Vec::new();
    for writers in WRITERS {
        let dir = base.join(format!("sacnav-{capacity}-{writers}"));
        let r = ingest_run(&dir, writers, capacity / u64::from(writers), Some(&cfg))?;
        let sample = run_sample_worker(&dir, CROPS.0, CROPS.1, SAMPLE_SECONDS)?;
        rows.push(ReplayPeerRow {
            replay: "sacnav".into(),
            capacity,
            writers,
            inserts_per_s: r.frames_per_s,
            gbps: r.gbps,
            crops_per_s: sample.crops_per_s,
            memory_bytes: bytes_under(&RunDir::new(&dir).shards()),
        });
        clean(&dir);
    }
    Ok(rows)
}

/// A peer at `capacity` frames with 1 and 2 writers.
fn peer_rows(
    python: &Path,
    replay: &str,
    base: &Path,
    capacity: u64,
    frame_bytes: usize,
) -> anyhow::Result<Vec<ReplayPeerRow>> {
    let mut rows = Vec::new();
    for writers in WRITERS {
        let dir = base.join(format!("{replay}-{capacity}-{writers}"));
        let _ = std::fs::remove_dir_all(&dir);
        let mut cmd = Process::new(python);
        match replay {
            "torchrl" => cmd
                .arg(peer_program("replay_peers.py"))
                .arg("torchrl")
                .arg("--dir")
                .arg(&dir),
            _ => cmd.arg(peer_program("reverb_peer.py")),
        };
        cmd.args(["--capacity", &capacity.to_string()])
            .args(["--frames", &capacity.to_string()])
            .args(["--writers", &writers.to_string()])
            .args(["--frame-bytes", &frame_bytes.to_string()])
            .args(["--batch", &CROPS.0.to_string()])
            .args(["--crop-len", &CROPS.1.to_string()])
            .args(["--seconds", &SAMPLE_SECONDS.to_string()]);
        let out = Proc::spawn(replay, &mut cmd)
            .with_context(|| {
                format!(
                    "starting {} (scripts/env.sh: sacnav_peers)",
                    python.display()
                )
            })?
            .wait_success(Duration::from_secs(1800))?;
        let line = out
            .lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .unwrap_or_default();
        let o: PeerOutput =
            serde_json::from_str(line).with_context(|| format!("{replay} printed {out:?}"))?;
        rows.push(ReplayPeerRow {
            replay: replay.into(),
            capacity,
            writers,
            inserts_per_s: o.frames_per_s,
            gbps: o.gbps,
            crops_per_s: o.crops_per_s,
            memory_bytes: o
                .storage_disk_bytes
                .or(o.server_max_rss_kib.map(|k| k * 1024))
                .unwrap_or(0),
        });
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(rows)
}

fn row<'a>(
    rows: &'a [ReplayPeerRow],
    replay: &str,
    capacity: u64,
    writers: u32,
) -> Option<&'a ReplayPeerRow> {
    rows.iter()
        .find(|r| r.replay == replay && r.capacity == capacity && r.writers == writers)
}

/// Measures sacnav and every peer given at each of `capacities`, with run directories
/// under `base`.
///
/// # Errors
/// When a replay or a peer program fails (its output is in the error).
pub fn replay_peers_bench(
    peers: &ReplayPeerInterpreters,
    base: &Path,
    capacities: &[u64],
) -> anyhow::Result<ReplayPeersFigures> {
    std::fs::create_dir_all(base)?;
    let frame_bytes = Config::load(None)?.layout.frame_bytes();
    let mut rows = Vec::new();
    for &capacity in capacities {
        rows.extend(sacnav_rows(base, capacity)?);
        if let Some(py) = &peers.torchrl {
            rows.extend(peer_rows(py, "torchrl", base, capacity, frame_bytes)?);
        }
        if let Some(py) = &peers.reverb {
            rows.extend(peer_rows(py, "reverb", base, capacity, frame_bytes)?);
        }
    }
    let mut ratios = Vec::new();
    for &capacity in capacities {
        for peer in ["torchrl", "reverb"] {
            let pair = |w| {
                Some((
                    row(&rows, "sacnav", capacity, w)?,
                    row(&rows, peer, capacity, w)?,
                ))
            };
            let (Some((s1, p1)), Some((s2, p2))) = (pair(1), pair(2)) else {
                continue;
            };
            ratios.push(ReplayPeerRatio {
                peer: peer.into(),
                capacity,
                ingest_1_writer: s1.inserts_per_s / p1.inserts_per_s,
                ingest_2_writers: s2.inserts_per_s / p2.inserts_per_s,
                sample: s1.crops_per_s / p1.crops_per_s,
            });
        }
    }
    Ok(ReplayPeersFigures {
        frame_bytes,
        batch: CROPS.0,
        crop_len: CROPS.1,
        rows,
        ratios,
    })
}

impl ReplayPeersFigures {
    /// Whether sacnav is at least `factor` × `peer` on every ratio, at every capacity (`None`
    /// in effect when the peer was not measured: then `false`).
    pub fn beats(&self, peer: &str, factor: f64) -> bool {
        let of_peer: Vec<&ReplayPeerRatio> =
            self.ratios.iter().filter(|r| r.peer == peer).collect();
        !of_peer.is_empty()
            && of_peer.iter().all(|r| {
                r.ingest_1_writer >= factor && r.ingest_2_writers >= factor && r.sample >= factor
            })
    }

    /// Prints the rows and the ratios.
    pub fn print_table(&self) {
        println!(
            "\nreplay peers, {} bytes a frame, crops B={} T={}:",
            self.frame_bytes, self.batch, self.crop_len
        );
        println!(
            "{:<9} {:>9} {:>8} {:>14} {:>8} {:>12} {:>11}",
            "replay", "frames", "writers", "inserts/s", "GB/s", "crops/s", "memory MB"
        );
        for r in &self.rows {
            println!(
                "{:<9} {:>9} {:>8} {:>14.0} {:>8.2} {:>12.0} {:>11.0}",
                r.replay,
                r.capacity,
                r.writers,
                r.inserts_per_s,
                r.gbps,
                r.crops_per_s,
                r.memory_bytes as f64 / 1e6
            );
        }
        for r in &self.ratios {
            println!(
                "sacnav over {} at {} frames: ingest {:.1} x (1 writer), {:.1} x (2 writers), crops {:.1} x",
                r.peer, r.capacity, r.ingest_1_writer, r.ingest_2_writers, r.sample
            );
        }
    }
}
