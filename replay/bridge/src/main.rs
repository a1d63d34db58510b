//! `sacnav-bridge`: collectors on other machines, through zenoh.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sacnav_bridge::{Export, ExportOptions, IdRange, Import, ImportOptions};
use sacnav_shared::{Config, ProcessLog, RunDir};

/// The sacnav bridge: carries a run's frames from collectors on other machines to the replay,
/// and the learner's weights back, over zenoh (TCP). Run `import` next to the replay and one
/// `export` on each collector machine; the replay, the store and the learner do not change.
/// Each export carries its own range of collector ids; the import refuses one that overlaps
/// another export's or the replay's own collectors'. Frames cross unchanged (header and body,
/// checksum included); a sender waits for a slow receiver instead of dropping frames.
#[derive(Debug, Parser)]
#[command(name = "sacnav-bridge", version, about, long_about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// On a collector machine: take the frames of the local collectors whose ids are in
    /// `--ids` (from the run in `--dir`, as a replay would) and send them to the import;
    /// pass the learner's weights to the local collectors. Waits for the import, and for it
    /// again after a break. Writes `<dir>/bridge-export-status.json` every status period.
    /// Exits 2 when the import refuses the ids. Stops on SIGINT/SIGTERM.
    Export {
        /// The collector machine's run directory (its collectors run with the same --dir).
        #[arg(long)]
        dir: PathBuf,
        /// The import's endpoint, `tcp/HOST:PORT` (repeatable).
        #[arg(long = "connect", required = true)]
        connect: Vec<String>,
        /// The collector ids this machine's collectors use, `FIRST..END` (END excluded).
        #[arg(long)]
        ids: IdRange,
        /// Config file (TOML): its [layout] must be the replay's. Default: the run
        /// directory's config.toml, else the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// The run's name, the same on both sides (several runs can share a network).
        #[arg(long, default_value = "sacnav")]
        run: String,
        /// This export's name among the run's exports (default: the host name).
        #[arg(long)]
        name: Option<String>,
    },
    /// Next to the replay: accept exports, publish their frames into the replay's services
    /// of their collector ids, and serve the learner's newest weights. Writes
    /// `<dir>/bridge-import-status.json` every status period. Stops on SIGINT/SIGTERM.
    Import {
        /// The replay's run directory.
        #[arg(long)]
        dir: PathBuf,
        /// Endpoint to listen on, `tcp/ADDR:PORT` (repeatable), e.g. tcp/0.0.0.0:7447.
        #[arg(long = "listen", required = true)]
        listen: Vec<String>,
        /// Config file (TOML). Default: the run directory's config.toml (the replay's), else
        /// the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// The run's name, the same on both sides.
        #[arg(long, default_value = "sacnav")]
        run: String,
    },
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| sacnav_bridge::check_name("export name", s).is_ok())
        .unwrap_or_else(|| "export".to_string())
}

/// Creates the run directory, loads the config (`explicit`, else the run's `config.toml`, else
/// the defaults) and returns it with the flag SIGINT and SIGTERM set.
fn prepare(dir: &Path, explicit: Option<PathBuf>) -> anyhow::Result<(Config, Arc<AtomicBool>)> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating run directory {}", dir.display()))?;
    let config = Config::load(RunDir::new(dir).config_or(explicit).as_deref())?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    Ok((config, stop))
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let args = Args::parse();
    ProcessLog::new("bridge").run(|| command(args))
}

fn command(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Export {
            dir,
            connect,
            ids,
            config,
            run,
            name,
        } => {
            let (config, stop) = prepare(&dir, config)?;
            let opts = ExportOptions {
                dir,
                config,
                connect,
                ids,
                run,
                name: name.unwrap_or_else(host_name),
            };
            let mut export = match Export::start(opts, &stop) {
                Ok(e) => e,
                Err(sacnav_bridge::ExportError::Stopped) => return Ok(()),
                Err(e @ sacnav_bridge::ExportError::Refused(_)) => {
                    tracing::error!("{e}");
                    std::process::exit(2);
                }
                Err(e) => return Err(e.into()),
            };
            export.run(&stop)?;
            tracing::info!("stopped after {} frames", export.frames());
            Ok(())
        }
        Command::Import {
            dir,
            listen,
            config,
            run,
        } => {
            let (config, stop) = prepare(&dir, config)?;
            let mut import = Import::start(ImportOptions {
                dir,
                config,
                listen,
                run,
            })?;
            tracing::info!("listening");
            import.run(&stop)?;
            tracing::info!("stopped after {} frames", import.frames());
            Ok(())
        }
    }
}
