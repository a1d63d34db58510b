//! The Python package's figures (`sacnav-bench --python`): `NavVectorEnv` steps, a Python
//! collector's published frames and crops through `sacnav.Replay`, each beside its Rust
//! counterpart measured in the same run: the two sides run in pairs, one right after the other
//! and which goes first alternating, so that a ratio compares runs a few seconds apart; each
//! figure is the median of [`PYTHON_RUNS`] runs ([`SAMPLE_PAIRS`] for sampling) and each ratio
//! the median of the pairs' ratios,
//! with their minimum and maximum (`tests/peer/python_bench.py` is the Python side).

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Duration;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::ingest::fill_store;
use super::render::COLLECTOR_BATCH;
use super::sample::run_sample_worker;
use super::sim_collector::{COLLECTOR_FRAMES, can_pin, on_cores, sim_collector_run};
use super::spread::{median, median_min_max};
use crate::{Proc, bin, wait_for_status};

/// Runs of each side of each figure.
pub const PYTHON_RUNS: usize = 5;
/// Frames in the store the samplers read.
const SAMPLE_STORE_FRAMES: u64 = 30_000;
/// Crops per batch and steps per crop of the samplers (the learner's defaults).
const SAMPLE_SHAPE: (usize, usize) = (32, 20);
/// Seconds of each sampling run: short, so that the two runs of a pair see the same machine
/// (on a shared one, either sampler's rate drifts by 1.5 x within a minute).
const SAMPLE_SECONDS: f64 = 1.0;
/// Pairs of sampling runs.
const SAMPLE_PAIRS: usize = 9;

/// The Python side's program, next to this crate's sources.
pub fn python_bench_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/python_bench.py")
}

/// `NavVectorEnv` of [`COLLECTOR_BATCH`] environments stepped from Python with uniform random
/// actions, beside the Rust collector with as many environments and its random policy
/// (`collector.steps_per_s`'s measurement, publishing to a replay), both on core 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PythonEnvFigures {
    /// Environments.
    pub envs: u32,
    /// Steps of every environment per second from Python (median).
    pub python_steps_per_s: f64,
    /// The Rust collector's (median).
    pub rust_steps_per_s: f64,
    /// Python's over Rust's: the median of the pairs' ratios.
    pub vs_rust: f64,
    /// The smallest pair's ratio.
    pub vs_rust_min: f64,
    /// The largest pair's ratio.
    pub vs_rust_max: f64,
    /// Every Python run's figure.
    pub python_runs: Vec<f64>,
    /// Every Rust run's figure.
    pub rust_runs: Vec<f64>,
    /// Whether both ran pinned to one core.
    pub pinned_to_one_core: bool,
}

/// A Python collector (`NavVectorEnv` with a `FramePublisher`) publishing into a live replay,
/// beside the Rust collector, both on core 0 with the replay on the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PythonPublishFigures {
    /// Environments.
    pub envs: u32,
    /// Frames the replay took per second from the Python collector (median).
    pub python_frames_per_s: f64,
    /// From the Rust collector (median).
    pub rust_frames_per_s: f64,
    /// Python's over Rust's: the median of the pairs' ratios.
    pub vs_rust: f64,
    /// The smallest pair's ratio.
    pub vs_rust_min: f64,
    /// The largest pair's ratio.
    pub vs_rust_max: f64,
    /// Every Python run's figure.
    pub python_runs: Vec<f64>,
    /// Every Rust run's figure.
    pub rust_runs: Vec<f64>,
}

/// Crops through `sacnav.Replay.sample` into one reused `Crops`, beside the Rust crop
/// sampler, each in a process of its own on the same store.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PythonSampleFigures {
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop.
    pub crop_len: usize,
    /// Frames in the store.
    pub store_frames: u64,
    /// Crops per second from Python (median).
    pub python_crops_per_s: f64,
    /// From the Rust sampler (median).
    pub rust_crops_per_s: f64,
    /// Python's over Rust's: the median of the pairs' ratios.
    pub vs_rust: f64,
    /// The smallest pair's ratio.
    pub vs_rust_min: f64,
    /// The largest pair's ratio.
    pub vs_rust_max: f64,
    /// Every Python run's figure.
    pub python_runs: Vec<f64>,
    /// Every Rust run's figure.
    pub rust_runs: Vec<f64>,
}

/// The three Python figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PythonFigures {
    /// `python_env`.
    pub env: PythonEnvFigures,
    /// `python_publish`.
    pub publish: PythonPublishFigures,
    /// `python_sample`.
    pub sample: PythonSampleFigures,
}

#[derive(Debug, Deserialize)]
struct PyEnvRun {
    steps_per_s: f64,
}

#[derive(Debug, Deserialize)]
struct PyPublishRun {
    frames_per_s: f64,
}

#[derive(Debug, Deserialize)]
struct PySampleRun {
    crops_per_s: f64,
}

impl PythonFigures {
    /// Prints the three lines of the benchmark's table.
    pub fn print_table(&self) {
        super::table::print_python(&self.env, &self.publish, &self.sample);
    }
}

/// The ratios `python[i] / rust[i]` of paired runs: (median, min, max).
fn pair_ratios(python: &[f64], rust: &[f64]) -> (f64, f64, f64) {
    let r: Vec<f64> = python.iter().zip(rust).map(|(p, r)| p / r).collect();
    median_min_max(&r)
}

/// Checks that `python` imports the package, naming how to install it when not.
fn check_python(python: &Path) -> anyhow::Result<()> {
    let out = Process::new(python)
        .args(["-c", "import sacnav"])
        .output()
        .with_context(|| format!("starting {}", python.display()))?;
    anyhow::ensure!(
        out.status.success(),
        "{} cannot import sacnav ({}); install the package into it: scripts/test.sh makes \
         target/python-venv with it, or pip install ./python",
        python.display(),
        String::from_utf8_lossy(&out.stderr).trim()
    );
    Ok(())
}

/// Runs the Python side `what` with `args`, on core 0 with one lavapipe thread when `pinned`,
/// and parses what it printed.
fn python_run<T: for<'de> Deserialize<'de>>(
    python: &Path,
    pinned: bool,
    what: &str,
    args: &[String],
) -> anyhow::Result<T> {
    let mut cmd = on_cores(pinned, "0", python);
    cmd.arg(python_bench_script())
        .arg(what)
        .args(args)
        .env("LP_NUM_THREADS", "1");
    let out =
        Proc::spawn(&format!("python {what}"), &mut cmd)?.wait_success(Duration::from_secs(300))?;
    let line = out.lines().last().unwrap_or_default();
    serde_json::from_str(line).with_context(|| format!("python {what} printed {out:?}"))
}

/// Measures the three figures under `base` with `python` (an interpreter with the package).
pub fn python_bench(python: &Path, base: &Path) -> anyhow::Result<PythonFigures> {
    check_python(python)?;
    let pinned = can_pin();
    let envs = COLLECTOR_BATCH;
    let dir = base.join("python-pipeline");
    std::fs::create_dir_all(&dir)?;
    let mut replay_cmd = on_cores(pinned, "1-1023", &bin("sacnav-replay"));
    let mut replay = Proc::spawn("replay", replay_cmd.args(["run", "--dir"]).arg(&dir))?;
    let measured = (|| -> anyhow::Result<(PythonEnvFigures, PythonPublishFigures)> {
        wait_for_status(&dir, Duration::from_secs(60), |_| true).context("replay did not start")?;
        let (mut py_env, mut py_pub, mut rust) = (Vec::new(), Vec::new(), Vec::new());
        let frames = COLLECTOR_FRAMES.to_string();
        for run in 0..PYTHON_RUNS {
            let rust_first = run % 2 == 0;
            if rust_first {
                rust.push(sim_collector_run(&dir, envs, "random", None, pinned)?.frames_per_s);
            }
            let args = [
                "--envs".into(),
                envs.to_string(),
                "--frames".into(),
                frames.clone(),
            ];
            py_env.push(python_run::<PyEnvRun>(python, pinned, "env", &args)?.steps_per_s);
            let mut args = args.to_vec();
            args.extend([
                "--dir".into(),
                dir.display().to_string(),
                "--id".into(),
                "200".into(),
            ]);
            py_pub.push(python_run::<PyPublishRun>(python, pinned, "publish", &args)?.frames_per_s);
            if !rust_first {
                rust.push(sim_collector_run(&dir, envs, "random", None, pinned)?.frames_per_s);
            }
        }
        let rust_median = median(&rust);
        let env_ratio = pair_ratios(&py_env, &rust);
        let pub_ratio = pair_ratios(&py_pub, &rust);
        Ok((
            PythonEnvFigures {
                envs,
                python_steps_per_s: median(&py_env),
                rust_steps_per_s: rust_median,
                vs_rust: env_ratio.0,
                vs_rust_min: env_ratio.1,
                vs_rust_max: env_ratio.2,
                python_runs: py_env,
                rust_runs: rust.clone(),
                pinned_to_one_core: pinned,
            },
            PythonPublishFigures {
                envs,
                python_frames_per_s: median(&py_pub),
                rust_frames_per_s: rust_median,
                vs_rust: pub_ratio.0,
                vs_rust_min: pub_ratio.1,
                vs_rust_max: pub_ratio.2,
                python_runs: py_pub,
                rust_runs: rust,
            },
        ))
    })();
    replay.stop(Duration::from_secs(20));
    let (env, publish) = measured?;

    let store = fill_store(&base.join("python-sample"), SAMPLE_STORE_FRAMES)?;
    let (batch, crop_len) = SAMPLE_SHAPE;
    let (mut py, mut rust) = (Vec::new(), Vec::new());
    let args = [
        "--dir".into(),
        store.display().to_string(),
        "--batch".into(),
        batch.to_string(),
        "--crop-len".into(),
        crop_len.to_string(),
        "--seconds".into(),
        SAMPLE_SECONDS.to_string(),
    ];
    for run in 0..SAMPLE_PAIRS {
        let rust_first = run % 2 == 0;
        if rust_first {
            rust.push(run_sample_worker(&store, batch, crop_len, SAMPLE_SECONDS)?.crops_per_s);
        }
        py.push(python_run::<PySampleRun>(python, false, "sample", &args)?.crops_per_s);
        if !rust_first {
            rust.push(run_sample_worker(&store, batch, crop_len, SAMPLE_SECONDS)?.crops_per_s);
        }
    }
    let ratio = pair_ratios(&py, &rust);
    let sample = PythonSampleFigures {
        batch,
        crop_len,
        store_frames: SAMPLE_STORE_FRAMES,
        python_crops_per_s: median(&py),
        rust_crops_per_s: median(&rust),
        vs_rust: ratio.0,
        vs_rust_min: ratio.1,
        vs_rust_max: ratio.2,
        python_runs: py,
        rust_runs: rust,
    };
    Ok(PythonFigures {
        env,
        publish,
        sample,
    })
}
