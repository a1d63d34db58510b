//! `sacnav-bench`: measures every hop of the pipeline in one run, beside the machine's own
//! memcpy bandwidth and a Unix-socket + serializer baseline, and prints a table and JSON.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sacnav_tests::bench::{
    BenchOptions, REPLAY_PEER_CAPACITIES, RepeatedReport, ReplayPeerInterpreters, clean,
    fill_store, ingest_series, learner_against_peer, measure_all, peer_python, python_bench,
    render_worker, replay_peers_bench, sample_worker, socket_sink,
};
use sacnav_tests::{held_by, owners_of_dirs};

/// Throughput of each hop of the sacnav pipeline on the default frame layout, with the
/// machine's memcpy bandwidth and a socket + serializer baseline measured in the same run.
///
/// Prints a table; with --json also writes the figures (keys: frame_bytes, layout,
/// memcpy_gbps, memcpy_samples_gbps, publish, ingest, ingest_disk, bridge, sample,
/// socket_baseline, home_generation, sim, learner, learner_paper, learner_peer, render,
/// collector, collector_learned, collector_learned_paper, python_env, python_publish,
/// python_sample, ratios, targets_met). The whole run is repeated --runs times (5 by default):
/// every figure is the median of the runs, with its minimum and maximum beside it in the JSON
/// (KEY_min, KEY_max) and, for the headline figures, in a table after the main one; every
/// ratio is the median of the runs' own ratios (each to the memcpy of its run); a target is
/// met when most runs met it. The JSON keeps every run's report under each_run.
///
/// What its own runs leave in /dev/shm or iceoryx2's directory is listed after the tables
/// (and under shm_left in the JSON) and removed; the exit status is then 1.
#[derive(Debug, Parser)]
#[command(name = "sacnav-bench", version, about, long_about)]
struct Args {
    #[command(subcommand)]
    worker: Option<Command>,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Frames of each replay ingest with 1, 2 and 4 synthetic collectors, over all its
    /// collectors: about 2 s a run here (runs of 0.3 s swung by up to 2 x from run to run;
    /// see the README's Benchmark section).
    #[arg(long, default_value_t = 1_000_000)]
    ingest_frames: u64,
    /// Frames each collector sends in the other runs: the ingest to the run directory's file
    /// system (2 collectors), the bridge and the socket baseline.
    #[arg(long, default_value_t = 150_000)]
    frames: u64,
    /// Seconds of each sampling run.
    #[arg(long, default_value_t = 3.0)]
    sample_seconds: f64,
    /// Whole runs of the benchmark combined (medians, with min and max).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=50))]
    runs: u32,
    /// Directory for the benchmark's run directories (default: a temporary one).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// Also time the learner's update written in PyTorch (tests/peer/learner_peer.py) on the
    /// same network and batch (key `learner_peer`), with this Python interpreter; without
    /// one, with that of a virtual environment made the first time with
    /// tests/peer/requirements.txt (PyTorch from PyPI, about 5 GB) in $SACNAV_PEER_ENV, else
    /// in target/peer-env.
    #[arg(long, value_name = "PYTHON", num_args = 0..=1)]
    peer: Option<Option<PathBuf>>,
    /// Also measure the Python package (keys `python_env`, `python_publish`,
    /// `python_sample`: NavVectorEnv steps, a Python collector's frames and crops through
    /// sacnav.Replay, each beside its Rust counterpart in this run) with this interpreter,
    /// which must have the package installed (scripts/bench.sh builds one in
    /// target/python-venv and passes it).
    #[arg(long, value_name = "PYTHON")]
    python: Option<PathBuf>,
    /// Also measure the replay peers (key `replay_peers`: TorchRL's and Reverb's replay
    /// beside sacnav's ingest and sampler at 30 k and 300 k frames), with the interpreters
    /// of --torchrl-python and --reverb-python.
    #[arg(long)]
    peers: bool,
    #[command(flatten)]
    replay_peers: ReplayPeerArgs,
}

/// The replay peers' interpreters.
#[derive(Debug, Clone, clap::Args)]
struct ReplayPeerArgs {
    /// Python with TorchRL (default: peer-env/bin/python of the target directory, made by
    /// scripts/env.sh sacnav_peers).
    #[arg(long, value_name = "PYTHON")]
    torchrl_python: Option<PathBuf>,
    /// Python with dm-reverb (default: peer-reverb-env/bin/python of the target directory).
    #[arg(long, value_name = "PYTHON")]
    reverb_python: Option<PathBuf>,
}

impl ReplayPeerArgs {
    /// The interpreters given, else the target directory's environments; an interpreter that
    /// is not there is an error that says how to make it.
    fn interpreters(&self) -> anyhow::Result<ReplayPeerInterpreters> {
        let target = peer_env_dir()?
            .parent()
            .map(PathBuf::from)
            .context("the peer environment has no parent directory")?;
        let pick = |given: &Option<PathBuf>, env: &str| -> anyhow::Result<PathBuf> {
            let path = given
                .clone()
                .unwrap_or_else(|| target.join(env).join("bin/python"));
            anyhow::ensure!(
                path.is_file(),
                "{} is missing: make the peers' environments with `source scripts/env.sh && sacnav_python && sacnav_peers`, or name one",
                path.display()
            );
            Ok(path)
        };
        Ok(ReplayPeerInterpreters {
            torchrl: Some(pick(&self.torchrl_python, "peer-env")?),
            reverb: Some(pick(&self.reverb_python, "peer-reverb-env")?),
        })
    }
}

/// Where `--peer` without an interpreter keeps its virtual environment: `$SACNAV_PEER_ENV`,
/// else `peer-env` in the target directory this program was built in.
fn peer_env_dir() -> anyhow::Result<PathBuf> {
    if let Some(dir) = std::env::var_os("SACNAV_PEER_ENV") {
        return Ok(PathBuf::from(dir));
    }
    let exe = std::env::current_exe().context("finding this program's path")?;
    let target = exe
        .parent()
        .and_then(|release| release.parent())
        .context("this program is not inside a target directory; set SACNAV_PEER_ENV")?;
    Ok(target.join("peer-env"))
}

#[derive(Debug, Subcommand)]
enum Command {
    /// (internal) Sample crops from a store for a while and print JSON figures.
    SampleWorker {
        #[arg(long)]
        dir: PathBuf,
        #[arg(long)]
        batch: usize,
        #[arg(long)]
        crop_len: usize,
        #[arg(long)]
        seconds: f64,
    },
    /// (internal) Render the camera view for a while and print JSON figures.
    RenderWorker {
        #[arg(long)]
        seconds: f64,
        #[arg(long, default_value_t = 1)]
        tiles: u32,
    },
    /// Fill the store of a run directory with `frames` synthetic frames (for sampling runs).
    Fill {
        #[arg(long)]
        dir: PathBuf,
        #[arg(long)]
        frames: u64,
    },
    /// The learner's `small` update (B = 32, T = 20, on a filled store) beside its PyTorch
    /// peer, alone: prints the `learner_peer` figures as JSON.
    LearnerPeer {
        /// A Python interpreter with PyTorch.
        #[arg(long, value_name = "PYTHON")]
        python: PathBuf,
        /// Timed burn updates.
        #[arg(long, default_value_t = 20)]
        updates: usize,
    },
    /// The Python package's figures alone (what --python adds to a full run): prints them as
    /// JSON.
    Python {
        /// An interpreter with the package installed.
        #[arg(long, value_name = "PYTHON")]
        python: PathBuf,
    },
    /// The replay peers alone (what --peers adds to a full run): TorchRL's and Reverb's
    /// replay beside sacnav's ingest and sampler; prints a table and the JSON.
    ReplayPeers {
        #[command(flatten)]
        peers: ReplayPeerArgs,
        /// Frames held by each comparison.
        #[arg(long, value_delimiter = ',', default_values_t = REPLAY_PEER_CAPACITIES)]
        capacities: Vec<u64>,
    },
    /// Replay ingest alone, run after run: memcpy, then 1, 2 and 4 synthetic collectors into
    /// a replay, each run's ratio to its own memcpy; prints the median, min and max of each
    /// and whether one collector's figure holds (median at least 0.6 x memcpy, max within
    /// 1.3 x min), and the JSON.
    Ingest {
        /// Runs.
        #[arg(long, default_value_t = 5)]
        runs: u32,
        /// Frames of each ingest, over all its collectors.
        #[arg(long, default_value_t = 1_000_000)]
        frames: u64,
        /// Also write the figures to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// (internal) Receive serialized frames on a Unix socket and print JSON figures.
    SocketSink {
        #[arg(long)]
        socket: PathBuf,
        #[arg(long)]
        frames: u64,
    },
}

/// The run directories under `base` (its folders, two levels down): where the benchmark ran.
fn run_dirs(base: &std::path::Path) -> Vec<PathBuf> {
    let mut dirs = vec![base.to_path_buf()];
    let mut level = vec![base.to_path_buf()];
    for _ in 0..2 {
        let mut next = Vec::new();
        for dir in &level {
            for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                if entry.file_type().is_ok_and(|t| t.is_dir()) {
                    next.push(entry.path());
                }
            }
        }
        dirs.extend(next.iter().cloned());
        level = next;
    }
    dirs
}

/// What the benchmark's own runs (the run directories under `base`) still hold in shared
/// memory: printed, removed, and given back as paths. Runs that others started meanwhile
/// are not looked at.
fn left_behind(base: &std::path::Path) -> Vec<String> {
    let left = held_by(&owners_of_dirs(&run_dirs(base)));
    if left.is_empty() {
        eprintln!(
            "shared memory: the benchmark's runs left nothing in /dev/shm or iceoryx2's directory"
        );
    } else {
        eprintln!(
            "shared memory: the benchmark's runs left {} entries (removed now):",
            left.len()
        );
    }
    left.iter()
        .map(|path| {
            eprintln!("  {}", path.display());
            let _ = std::fs::remove_file(path).or_else(|_| std::fs::remove_dir_all(path));
            path.display().to_string()
        })
        .collect()
}

/// Exit status 1 when the runs left anything (after the figures are out).
fn exit_if_left(left: &[String]) {
    if !left.is_empty() {
        std::process::exit(1);
    }
}

fn main() -> anyhow::Result<()> {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let args = Args::parse();
    match args.worker {
        Some(Command::SampleWorker {
            dir,
            batch,
            crop_len,
            seconds,
        }) => println!(
            "{}",
            serde_json::to_string(&sample_worker(&dir, batch, crop_len, seconds)?)?
        ),
        Some(Command::SocketSink { socket, frames }) => {
            println!("{}", serde_json::to_string(&socket_sink(&socket, frames)?)?)
        }
        Some(Command::Fill { dir, frames }) => {
            fill_store(&dir, frames)?;
        }
        Some(Command::RenderWorker { seconds, tiles }) => {
            println!(
                "{}",
                serde_json::to_string(&render_worker(seconds, tiles)?)?
            )
        }
        Some(Command::Python { python }) => {
            let tmp = tempfile::tempdir()?;
            let figures = python_bench(&python, tmp.path());
            for name in ["python-pipeline", "python-sample"] {
                clean(&tmp.path().join(name));
            }
            let figures = figures?;
            figures.print_table();
            println!("{}", serde_json::to_string(&figures)?);
        }
        Some(Command::ReplayPeers { peers, capacities }) => {
            let tmp = tempfile::tempdir()?;
            let figures = replay_peers_bench(&peers.interpreters()?, tmp.path(), &capacities)?;
            figures.print_table();
            println!("{}", serde_json::to_string(&figures)?);
        }
        Some(Command::Ingest { runs, frames, json }) => {
            anyhow::ensure!(runs > 0, "--runs must be at least 1");
            let tmp = tempfile::tempdir()?;
            let figures = ingest_series(tmp.path(), frames, runs);
            let left = left_behind(tmp.path());
            drop(tmp);
            let figures = figures?;
            figures.print_table();
            let mut value = serde_json::to_value(&figures)?;
            value["shm_left"] = serde_json::json!(left);
            let text = serde_json::to_string_pretty(&value)?;
            if let Some(path) = json {
                std::fs::write(&path, &text)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            println!("{text}");
            exit_if_left(&left);
        }
        Some(Command::LearnerPeer { python, updates }) => {
            let tmp = tempfile::tempdir()?;
            let figures = learner_against_peer(tmp.path(), &python, updates);
            clean(&tmp.path().join("learner"));
            println!("{}", serde_json::to_string(&figures?)?);
        }
        None => {
            let tmp = tempfile::tempdir()?;
            let base = args.dir.clone().unwrap_or_else(|| tmp.path().to_path_buf());
            std::fs::create_dir_all(&base)?;
            let peer = match &args.peer {
                None => None,
                Some(Some(python)) => Some(python.clone()),
                Some(None) => Some(peer_python(&peer_env_dir()?)?),
            };
            let opts = BenchOptions {
                ingest_frames: args.ingest_frames,
                frames: args.frames,
                sample_seconds: args.sample_seconds,
                peer,
                python: args.python.clone(),
                replay_peers: if args.peers {
                    Some(args.replay_peers.interpreters()?)
                } else {
                    None
                },
            };
            let mut reports = Vec::new();
            for run in 1..=args.runs {
                eprintln!("run {run} of {}", args.runs);
                let run_base = base.join(format!("run-{run}"));
                std::fs::create_dir_all(&run_base)?;
                let result = measure_all(&opts, &run_base);
                // Shards live on /dev/shm: remove them whether or not the measurements
                // succeeded.
                for entry in std::fs::read_dir(&run_base)?.flatten() {
                    if sacnav_shared::RunDir::new(entry.path()).shards().exists() {
                        clean(&entry.path());
                    }
                }
                reports.push(result?);
            }
            let left = left_behind(&base);
            drop(tmp);
            let mut report = RepeatedReport::combine(&reports)?;
            report.median.print_table();
            report.print_spread();
            report.json["shm_left"] = serde_json::json!(left);
            if let Some(path) = &args.json {
                std::fs::write(path, serde_json::to_string_pretty(&report.json)?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            exit_if_left(&left);
        }
    }
    Ok(())
}
