//! The command line of `sacnav study`.

use std::path::{Path, PathBuf};

use clap::Args;

/// What `sacnav study --help` says about it.
pub const STUDY_HELP: &str = "\
Runs a study: every arm of the study file trained with every seed to the study's budget (in
learner updates or environment steps, never in time), each run's final checkpoint evaluated
on the study's episodes with each of its collision modes, the baselines (random, roomba,
tgt, oracle) on the same episodes, then the tables and figures.

Big files (each run's replay, logs and checkpoints) go under --dir; the small results go
under --results, apart, so they can be kept in a repository:
  runs/<arm>-seed<seed>/  config.toml (the run's whole config), eval-<mode>.json (with every
                          episode's outcome), progress.jsonl (the learning curve), result.json
  baselines/<policy>-<mode>.json
  human/<split>-<mode>/<rater>.json
                          what people drove in sacnav-viewer on any of the study's run
                          directories (`sacnav-viewer --dir DIR/<run> --split S --mode M`),
                          kept from there each time the tables are written
  table.md, table.json    per arm the mean over seeds with 95 % bootstrap intervals (seeds
                          and one set of floors for all of them); the best arm minus each
                          other arm and each baseline, paired on the same floors; arms
                          alike but for the goal mask side by side by goal class; people
                          beside every policy on the episodes they drove
  spl-by-distance.png, learning-curves.png
  log.jsonl               every training started, every run finished

A study stopped (Ctrl-C) or killed goes on where it stopped when started again with the
same --results: a finished run (its result.json) is never redone, a trained run whose
evaluation was cut short is only evaluated, a training cut short starts again. Results made
by another study, or by another version of one of its runs' configs, are refused.

--tables-only writes the tables and figures of the runs finished so far and exits.

Ctrl-C (or SIGTERM) stops the runs under way and keeps every finished one (exit status
130). Exit status: 0 when every run is done and the tables are written, 1 when a run or a
step failed (the others still run), 2 for a bad command line or study file.";

/// The options of `sacnav study` (see [`STUDY_HELP`]).
#[derive(Debug, Clone, Args)]
pub struct StudyArgs {
    /// The study file (TOML: base, seeds, budget, eval, [[arm]] name and config).
    pub file: PathBuf,
    /// Folder of the runs' big files (default: runs/studies/<study file's name>).
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    /// Folder of the small results (default: DIR/results).
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Runs trained at once (each one a replay, a learner and its collectors).
    #[arg(long, value_name = "K", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=64))]
    pub parallel: u32,
    /// Collector processes of each run.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub collectors: u32,
    /// Environments each collector steps together.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    pub envs: u32,
    /// Threads of each evaluation (default: every core, shared by the runs at once).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub eval_threads: Option<u32>,
    /// Only write the tables and figures of the runs finished so far, then exit: nothing is
    /// trained or evaluated.
    #[arg(long)]
    pub tables_only: bool,
    /// Directory of the sacnav binaries (default: $SACNAV_BIN, else this program's own).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}

impl StudyArgs {
    /// The folder of the runs' big files.
    pub fn runs_dir(&self) -> PathBuf {
        self.dir.clone().unwrap_or_else(|| {
            let stem = self
                .file
                .file_stem()
                .map_or_else(|| "study".into(), |s| s.to_string_lossy().into_owned());
            Path::new("runs").join("studies").join(stem)
        })
    }

    /// The folder of the small results.
    pub fn results_dir(&self) -> PathBuf {
        self.results
            .clone()
            .unwrap_or_else(|| self.runs_dir().join("results"))
    }
}
