//! `sacnav-replay`: the replay process, and tools for its run directories.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sacnav_replay::{Ingest, ReplayStatus, clean_run_dir, sweep_dead_nodes};
use sacnav_shared::{Config, CountFile, ProcessLog, RunDir, RunIpc, write_atomic};
use sacnav_store::{ShardStore, verify_run_dir};

/// The sacnav replay: subscribes to every collector of a run, validates each frame, groups
/// frames into unrolls (up to `replay.max_unroll` steps, cut at episode end) and appends them
/// into pre-allocated, memory-mapped shard files. Readers see an unroll once it is committed;
/// when the shards are full the oldest unrolls are evicted. Restarting on the same directory
/// recovers every committed unroll.
#[derive(Debug, Parser)]
#[command(name = "sacnav-replay", version, about, long_about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the replay until SIGINT/SIGTERM. Writes `<dir>/replay-status.json` every
    /// `replay.status_interval_ms`, and the frames it has committed to `<dir>/inserted-frames`
    /// (what collectors read to hold `learner.sample_ratio`).
    Run {
        /// Run directory: shards (or a `shards` symlink to /dev/shm), status, layout.
        #[arg(long)]
        dir: PathBuf,
        /// Config file (TOML); defaults apply to everything it leaves out.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Check the store against every rule of replay/store/FORMAT.md: each committed frame
    /// (header, sequence, checksum, bumped flag), each index record (length, slots, unused
    /// slot entries, sequence number, flags against its last frame, never-written records
    /// below the commit count) and, when no replay is writing it, the index counters. Prints
    /// `{"unrolls", "frames", "bad_frames", "bad_records", "counters_checked",
    /// "problems_by_kind": {kind: count}, "problems": [the first 20 described]}` and exits 1
    /// when anything is wrong.
    Verify {
        /// Run directory.
        #[arg(long)]
        dir: PathBuf,
    },
    /// Remove the iceoryx2 files a run's processes left behind and, unless `--keep-shards`, its
    /// shards (including the /dev/shm directory behind `shards`). Refuses while a replay runs.
    /// With `--orphans` instead of `--dir`: remove every /dev/shm shard directory whose run
    /// directory was deleted.
    Clean {
        /// Run directory.
        #[arg(long, required_unless_present = "orphans")]
        dir: Option<PathBuf>,
        /// Keep the shards; remove only shared-memory leftovers.
        #[arg(long)]
        keep_shards: bool,
        /// Remove /dev/shm shard directories whose run directory no longer exists.
        #[arg(long, conflicts_with = "dir")]
        orphans: bool,
    },
    /// List iceoryx2 files left by the run's processes (exit 1 if there are any).
    Leftovers {
        /// Run directory.
        #[arg(long)]
        dir: PathBuf,
    },
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let args = Args::parse();
    ProcessLog::new("replay").run(|| command(args))
}

fn command(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Run { dir, config } => run(&dir, config.as_deref()),
        Command::Verify { dir } => {
            let report = verify_run_dir(&dir)?;
            println!("{}", serde_json::to_string(&report)?);
            if !report.is_clean() {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Clean {
            dir,
            keep_shards,
            orphans,
        } => {
            if orphans {
                for removed in sacnav_store::remove_orphans().context("scanning /dev/shm")? {
                    println!("removed {}", removed.display());
                }
                return Ok(());
            }
            let Some(dir) = dir else {
                anyhow::bail!("clean needs --dir DIR or --orphans")
            };
            Ok(clean_run_dir(&dir, keep_shards)?)
        }
        Command::Leftovers { dir } => {
            let run = RunIpc::for_dir(&dir)?;
            let files = run.leftover_files();
            for f in &files {
                println!("{}", f.display());
            }
            if !files.is_empty() {
                std::process::exit(1);
            }
            Ok(())
        }
    }
}

fn run(dir: &Path, config_path: Option<&Path>) -> anyhow::Result<()> {
    let config = Config::load(config_path)?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating run directory {}", dir.display()))?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    let (store, recovery) = ShardStore::open(dir, &config)?;
    tracing::info!(
        "store {} slots of {} bytes; recovered {} unrolls ({} frames), discarded {}",
        store.total_slots(),
        config.layout.frame_bytes(),
        recovery.unrolls,
        recovery.frames,
        recovery.discarded
    );
    let run_dir = RunDir::new(dir);
    write_atomic(
        &run_dir.layout_file(),
        format!("{}\n", config.layout).as_bytes(),
    )?;
    write_atomic(&run_dir.config_file(), config.to_toml().as_bytes())?;
    let inserted = CountFile::create(&run_dir.insert_counter(), store.counters().committed_frames)?;
    let run = RunIpc::for_dir(dir)?;
    let mut ingest = Ingest::new(run.clone(), config, store, recovery)?.count_inserts(inserted);
    let json_path = run_dir.status_json();
    ingest.run(&stop, |status: &ReplayStatus| {
        if let Ok(json) = serde_json::to_vec(status) {
            let _ = write_atomic(&json_path, &json);
        }
    })?;
    let c = ingest.counters();
    tracing::info!(
        "stopped after {} frames, {} unrolls, {} invalid",
        c.frames,
        c.unrolls,
        c.invalid
    );
    // With the replay's own node gone, what dead processes' nodes iceoryx2 could not clean
    // (killed while being created or cleaned) goes too.
    drop(ingest);
    let swept = sweep_dead_nodes(&run);
    if !swept.is_empty() {
        tracing::info!("removed {} files of dead processes' nodes", swept.len());
    }
    Ok(())
}
