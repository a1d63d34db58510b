//! The learner's SAC update beside a PyTorch peer of the same network and batch
//! (`tests/peer/learner_peer.py`), timed in the same benchmark run.

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Duration;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::ingest::fill_store;
use super::learner::{last_json, learner_bench};
use super::report::LearnerFigures;
use crate::Proc;

/// The peer program, next to this crate's sources.
pub fn peer_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/learner_peer.py")
}

/// What one run of the peer printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerRun {
    /// The framework ("pytorch").
    pub framework: String,
    /// Its version.
    pub version: String,
    /// Intra-op threads it ran with.
    pub threads: usize,
    /// Trained parameters of its network.
    pub parameters: usize,
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop.
    pub crop_len: usize,
    /// Timed updates.
    pub updates: usize,
    /// Median milliseconds per update.
    pub ms_per_update: f64,
}

/// burn's update against the peer's, on the same network and batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerFigures {
    /// The peer at one thread and at the learner's thread count.
    pub runs: Vec<PeerRun>,
    /// The peer's fastest median (over the thread counts tried).
    pub peer_ms_per_update: f64,
    /// burn's median update alone (`LearnerFigures::ms_update_only`), from the same run.
    pub burn_ms_per_update: f64,
    /// burn's time over the peer's fastest.
    pub burn_vs_peer: f64,
}

/// Runs the peer with `python` at one thread and at the machine's thread count (burn's),
/// on `learner`'s batch, and sets burn's update time beside the faster. The networks must
/// have the same parameter count, or the comparison would not be of the same network.
pub fn peer_bench(python: &Path, learner: &LearnerFigures) -> anyhow::Result<PeerFigures> {
    let script = peer_script();
    anyhow::ensure!(
        script.is_file(),
        "the peer program {} is missing",
        script.display()
    );
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut counts = vec![1, threads];
    counts.dedup();
    let mut runs = Vec::new();
    for t in counts {
        let mut cmd = Process::new(python);
        cmd.arg(&script)
            .args(["--batch", &learner.batch.to_string()])
            .args(["--crop-len", &learner.crop_len.to_string()])
            .args(["--updates", "20", "--threads", &t.to_string()]);
        let out = Proc::spawn(&format!("learner peer ({t} threads)"), &mut cmd)
            .with_context(|| {
                format!(
                    "starting {} (set up by sacnav-bench --peer)",
                    python.display()
                )
            })?
            .wait_success(Duration::from_secs(600))?;
        let run: PeerRun = last_json(&out, "the learner peer")?;
        anyhow::ensure!(
            run.parameters == learner.parameters,
            "the peer's network has {} parameters, burn's {}: not the same network",
            run.parameters,
            learner.parameters
        );
        runs.push(run);
    }
    let peer = runs
        .iter()
        .map(|r| r.ms_per_update)
        .fold(f64::INFINITY, f64::min);
    Ok(PeerFigures {
        runs,
        peer_ms_per_update: peer,
        burn_ms_per_update: learner.ms_update_only,
        burn_vs_peer: learner.ms_update_only / peer,
    })
}

/// The `small` update of the default config beside the peer, alone: a store of 4,096
/// synthetic frames under `base`, `updates` timed burn updates, then the peer.
pub fn learner_against_peer(
    base: &Path,
    python: &Path,
    updates: usize,
) -> anyhow::Result<PeerFigures> {
    let config = sacnav_shared::Config::load(None)?;
    let (batch, crop_len) = (
        config.sampler.batch as usize,
        config.sampler.crop_len as usize,
    );
    let dir = fill_store(&base.join("learner"), 4096)?;
    let learner = learner_bench(&dir, "small", updates, batch, crop_len)?;
    peer_bench(python, &learner)
}

/// The peer's pinned requirements, next to its program.
pub fn peer_requirements() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/requirements.txt")
}

/// A Python interpreter with the peer's requirements: that of the virtual environment
/// `env_dir`, made the first time (or when the requirements changed) with `python3 -m venv`
/// and `pip install -r tests/peer/requirements.txt` (PyTorch from PyPI, about 5 GB). A copy of
/// the requirements inside `env_dir` says what it holds.
pub fn peer_python(env_dir: &Path) -> anyhow::Result<PathBuf> {
    let wanted = peer_requirements();
    let want = std::fs::read(&wanted).with_context(|| format!("reading {}", wanted.display()))?;
    let held = env_dir.join("requirements.txt");
    let python = env_dir.join("bin/python");
    if std::fs::read(&held).ok().as_deref() == Some(want.as_slice()) && python.is_file() {
        return Ok(python);
    }
    eprintln!(
        "bench: setting up the PyTorch peer in {} (once)",
        env_dir.display()
    );
    let run = |cmd: &mut Process, what: &str| -> anyhow::Result<()> {
        let status = cmd.status().with_context(|| format!("running {what}"))?;
        anyhow::ensure!(status.success(), "{what} failed ({status})");
        Ok(())
    };
    run(
        Process::new("python3").args(["-m", "venv"]).arg(env_dir),
        "python3 -m venv (Debian: apt-get install python3-venv)",
    )?;
    run(
        Process::new(env_dir.join("bin/pip"))
            .args(["install", "--quiet", "-r"])
            .arg(&wanted),
        "pip install -r tests/peer/requirements.txt",
    )?;
    std::fs::write(&held, &want).with_context(|| format!("writing {}", held.display()))?;
    Ok(python)
}
