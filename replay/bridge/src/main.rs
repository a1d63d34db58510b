//! `sacnav-bridge`: collectors on other machines, through zenoh.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sacnav_bridge::{
    Export, ExportOptions, IdRange, Import, ImportOptions, LinkSecurity, check_endpoint,
    make_run_certificates,
};
use sacnav_shared::{Config, ProcessLog, RunDir};

/// The sacnav bridge: carries a run's frames from collectors on other machines to the replay,
/// and the learner's weights back, over zenoh. Run `import` next to the replay and one
/// `export` on each collector machine; the replay, the store and the learner do not change.
/// Links are mutual TLS (`tls/HOST:PORT`) with the run's certificates, named in the config's
/// [bridge] table (`certs` makes them): each side takes only a peer with a certificate of the
/// run's authority. Plain TCP (`tcp/HOST:PORT`) only with --plain-tcp.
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
        /// The import's endpoint, `tls/HOST:PORT` (repeatable; `tcp/HOST:PORT` with
        /// --plain-tcp).
        #[arg(long = "connect", required = true)]
        connect: Vec<String>,
        /// Plain TCP links, with neither encryption nor authentication: only on a network
        /// where everyone who can reach the import may send frames.
        #[arg(long)]
        plain_tcp: bool,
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
        /// Endpoint to listen on, `tls/ADDR:PORT` (repeatable), e.g. tls/0.0.0.0:7447
        /// (`tcp/ADDR:PORT` with --plain-tcp).
        #[arg(long = "listen", required = true)]
        listen: Vec<String>,
        /// Plain TCP links, with neither encryption nor authentication: only on a network
        /// where everyone who can reach this port may send frames.
        #[arg(long)]
        plain_tcp: bool,
        /// Config file (TOML). Default: the run directory's config.toml (the replay's), else
        /// the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// The run's name, the same on both sides.
        #[arg(long, default_value = "sacnav")]
        run: String,
    },
    /// Makes a run's certificates in `--out`: its authority (ca.pem, and ca-key.pem, which
    /// signs certificates for exports added later: keep it off the collector machines), the
    /// import's (import.pem, import-key.pem, naming each --import-host) and one pair for each
    /// --export (NAME.pem, NAME-key.pem). Files are readable by their user alone; copy
    /// ca.pem and a machine's own pair to each machine and name them in its config's
    /// [bridge] table. Refuses a folder that holds an authority already.
    Certs {
        /// Folder to write the certificates into (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// A host name or address the exports connect to the import by (repeatable): its
        /// certificate must name the host of every export's --connect.
        #[arg(long = "import-host", required = true)]
        import_hosts: Vec<String>,
        /// An export's name (repeatable): its certificate's files are named after it.
        #[arg(long = "export")]
        exports: Vec<String>,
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
            plain_tcp,
            ids,
            config,
            run,
            name,
        } => {
            let (config, stop) = prepare(&dir, config)?;
            let security = LinkSecurity::from_config(&config.bridge, plain_tcp);
            for e in &connect {
                check_endpoint(e, &security)?;
            }
            let opts = ExportOptions {
                dir,
                config,
                connect,
                security,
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
            plain_tcp,
            config,
            run,
        } => {
            let (config, stop) = prepare(&dir, config)?;
            let security = LinkSecurity::from_config(&config.bridge, plain_tcp);
            for e in &listen {
                check_endpoint(e, &security)?;
            }
            let mut import = Import::start(ImportOptions {
                dir,
                config,
                listen,
                security,
                run,
            })?;
            tracing::info!("listening");
            import.run(&stop)?;
            tracing::info!("stopped after {} frames", import.frames());
            Ok(())
        }
        Command::Certs {
            out,
            import_hosts,
            exports,
        } => {
            let made = make_run_certificates(&out, &import_hosts, &exports)?;
            println!("authority: {}", made.ca_certificate.display());
            println!(
                "authority's key: {} (keep it off the collector machines)",
                made.ca_key.display()
            );
            for pair in &made.pairs {
                println!(
                    "{}: {} and {}",
                    pair.name,
                    pair.certificate.display(),
                    pair.private_key.display()
                );
            }
            Ok(())
        }
    }
}
