//! `sacnav-leftovers`: what the runs of a test or benchmark command left in `/dev/shm` and in
//! iceoryx2's state directory. `snapshot FILE` before the command, `check FILE` after it:
//! `check` lists every file and directory of a run that started in between and exits with 1
//! when there is any (`--remove` removes them after listing them).

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sacnav_tests::ShmSnapshot;

#[derive(Debug, Parser)]
#[command(name = "sacnav-leftovers", version, about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Writes the runs present now (JSON) to FILE.
    Snapshot {
        /// Where the snapshot goes.
        file: PathBuf,
    },
    /// Lists what runs that were not in the snapshot FILE left; exit status 1 when anything.
    Check {
        /// A snapshot written by `snapshot`.
        file: PathBuf,
        /// Remove what it lists (the exit status still says it was there).
        #[arg(long)]
        remove: bool,
        /// What the check is after, for its message (e.g. "scripts/test.sh").
        #[arg(long, default_value = "the command")]
        after: String,
    },
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    match args.command {
        Command::Snapshot { file } => {
            let snapshot = ShmSnapshot::take();
            std::fs::write(&file, serde_json::to_vec_pretty(&snapshot)?)
                .with_context(|| format!("writing {}", file.display()))?;
        }
        Command::Check {
            file,
            remove,
            after,
        } => {
            let text =
                std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
            let snapshot: ShmSnapshot = serde_json::from_slice(&text)
                .with_context(|| format!("{} is not a snapshot", file.display()))?;
            let left = snapshot.left_since();
            if left.is_empty() {
                println!("nothing left in /dev/shm or iceoryx2's directory after {after}");
                return Ok(());
            }
            eprintln!("{} entries left after {after}:", left.len());
            for path in &left {
                eprintln!("  {}", path.display());
                if remove {
                    let _ = std::fs::remove_file(path).or_else(|_| std::fs::remove_dir_all(path));
                }
            }
            std::process::exit(1);
        }
    }
    Ok(())
}
