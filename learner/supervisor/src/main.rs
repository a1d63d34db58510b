//! `sacnav`: the supervisor of a sacnav run (see the library's docs).

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::{CommandFactory, Parser, Subcommand, error::ErrorKind};
use sacnav_supervisor::{
    Interrupts, LAUNCH_HELP, LaunchArgs, LaunchPlan, Launcher, LogFormat, Outcome, SOAK_HELP,
    STUDY_HELP, Soak, SoakArgs, SoakPlan, Study, StudyArgs, StudyFile, StudyLayout, StudyOptions,
    StudyPlan, TRAIN_HELP, TrainArgs, TrainOutcome, TrainPlan, Trainer, init_logging,
};

/// The sacnav supervisor: runs the processes of a run, restarts the ones that die and stops
/// them in order.
#[derive(Debug, Parser)]
#[command(name = "sacnav", version, about, long_about)]
struct Cli {
    /// Form of the supervisor's records (on standard error and in logs/launch.log); RUST_LOG
    /// filters them (default: warn, the supervisor's own from info).
    #[arg(long, value_enum, global = true, default_value_t = LogFormat::Text)]
    log_format: LogFormat,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Start a run: one replay, N collectors and optionally the learner, supervised.
    #[command(long_about = LAUNCH_HELP)]
    Launch(LaunchArgs),
    /// Train a policy for a while, evaluating it as it learns, and leave a report.
    #[command(long_about = TRAIN_HELP)]
    Train(TrainArgs),
    /// Run the learning loop while killing its processes, then check that nothing was lost.
    #[command(long_about = SOAK_HELP)]
    Soak(SoakArgs),
    /// Run a study: every arm with every seed trained to its budget and evaluated, the
    /// baselines on the same episodes, then tables with intervals; resumable.
    #[command(long_about = STUDY_HELP)]
    Study(StudyArgs),
    /// Check a study file and list its runs: every arm with every seed, each run's whole config
    /// (base, the arm's values, the seed) checked as a run would check it.
    PlanStudy {
        /// The study file (TOML: base, seeds, budget, eval, [[arm]] name and config).
        file: std::path::PathBuf,
        /// Also write each run's config to DIR/<arm>-seed<seed>.toml.
        #[arg(long, value_name = "DIR")]
        write: Option<std::path::PathBuf>,
    },
}

/// The exit status of a training run skipped by a second interrupt.
const INTERRUPTED: u8 = 130;

fn main() -> ExitCode {
    // Everything the run creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let cli = Cli::parse();
    match cli.command {
        Command::Launch(args) => launch(&args, cli.log_format),
        Command::Train(args) => train(&args, cli.log_format),
        Command::Soak(args) => soak(&args, cli.log_format),
        Command::Study(args) => study(&args, cli.log_format),
        Command::PlanStudy { file, write } => plan_study(&file, write.as_deref()),
    }
}

/// A bad command line: clap's message on standard error and exit status 2.
fn refuse(subcommand: &str, err: impl std::fmt::Display) -> ! {
    let mut cmd = Cli::command();
    cmd.build();
    match cmd.find_subcommand_mut(subcommand) {
        Some(sub) => sub.error(ErrorKind::ValueValidation, err).exit(),
        None => cmd.error(ErrorKind::ValueValidation, err).exit(),
    }
}

fn launch(args: &LaunchArgs, format: LogFormat) -> ExitCode {
    let mut plan = LaunchPlan::new(args).unwrap_or_else(|err| refuse("launch", err));
    plan.log_format = format.into();
    let run = || -> anyhow::Result<Outcome> {
        let launch_log = plan.run.launch_log();
        let launcher = Launcher::new(plan.clone())?;
        init_logging(&launch_log, format)?;
        let stop = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
            signal_hook::flag::register(signal, Arc::clone(&stop))?;
        }
        Ok(launcher.run(&stop)?)
    };
    match run() {
        Ok(Outcome::Succeeded) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::FAILURE,
        Err(err) => failed("launch", &err),
    }
}

fn train(args: &TrainArgs, format: LogFormat) -> ExitCode {
    let mut plan = TrainPlan::new(args).unwrap_or_else(|err| refuse("train", err));
    plan.launch.log_format = format.into();
    let run = || -> anyhow::Result<TrainOutcome> {
        plan.create_dirs()?;
        init_logging(&plan.run().launch_log(), format)?;
        let stop = Arc::new(AtomicBool::new(false));
        let interrupts = Interrupts::install(
            Arc::clone(&stop),
            || {
                tracing::info!(
                    "stopping the training early; the final evaluation follows (interrupt again to skip it)"
                );
            },
            || tracing::warn!("interrupted again: skipping the rest"),
        )?;
        Ok(Trainer::new(plan.clone()).run(stop, &interrupts)?)
    };
    match run() {
        Ok(TrainOutcome::Reported) => ExitCode::SUCCESS,
        Ok(TrainOutcome::Failed) => ExitCode::FAILURE,
        Ok(TrainOutcome::Interrupted) => ExitCode::from(INTERRUPTED),
        Err(err) => failed("train", &err),
    }
}

fn plan_study(file: &std::path::Path, write: Option<&std::path::Path>) -> ExitCode {
    let run = || -> anyhow::Result<()> {
        let study = StudyFile::load(file)?;
        let plan = StudyPlan::new(&study, file)?;
        for line in plan.lines() {
            println!("{line}");
        }
        if let Some(dir) = write {
            let written = plan
                .write_configs(dir)
                .map_err(|e| anyhow::anyhow!("writing the configs into {}: {e}", dir.display()))?;
            println!("wrote {} configs into {}", written.len(), dir.display());
        }
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => failed("plan-study", &err),
    }
}

fn study(args: &StudyArgs, format: LogFormat) -> ExitCode {
    let file = StudyFile::load(&args.file).unwrap_or_else(|err| refuse("study", err));
    let plan = StudyPlan::new(&file, &args.file).unwrap_or_else(|err| {
        let cause = std::error::Error::source(&err).map(|c| format!(": {c}"));
        refuse("study", format!("{err}{}", cause.unwrap_or_default()))
    });
    let layout = StudyLayout::new(args.runs_dir(), args.results_dir());
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let options = StudyOptions {
        parallel: args.parallel,
        collectors: args.collectors,
        envs: args.envs,
        eval_threads: args
            .eval_threads
            .map_or_else(|| (cores / args.parallel as usize).max(1), |t| t as usize),
        bin_dir: args.bin_dir.clone(),
    };
    let run = || -> anyhow::Result<sacnav_supervisor::StudyOutcome> {
        for dir in [layout.results(), layout.runs()] {
            std::fs::create_dir_all(dir)
                .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
        }
        init_logging(&layout.runs().join("study.log"), format)?;
        let stop = Arc::new(AtomicBool::new(false));
        let _interrupts = Interrupts::install(
            Arc::clone(&stop),
            || {
                tracing::info!(
                    "stopping the runs under way; the finished ones are kept (interrupt again to leave at once)"
                );
            },
            || std::process::exit(i32::from(INTERRUPTED)),
        )?;
        let study = Study::new(plan, layout.clone(), options);
        if args.tables_only {
            let done = study.write_tables()?;
            tracing::info!(
                "tables of {done} finished runs in {}",
                layout.table_md().display()
            );
            return Ok(sacnav_supervisor::StudyOutcome {
                done,
                failed: Vec::new(),
                stopped: false,
            });
        }
        tracing::info!(
            "study {}: {} runs, each evaluated on {} episodes; results in {}",
            args.file.display(),
            file.arms.len() * file.seeds.len(),
            study.episodes(),
            layout.results().display()
        );
        Ok(study.run(&stop)?)
    };
    match run() {
        Ok(outcome) => {
            for (name, why) in &outcome.failed {
                tracing::error!("run {name} failed: {why}");
            }
            tracing::info!(
                "{} runs done, {} failed; tables in {}",
                outcome.done,
                outcome.failed.len(),
                layout.table_md().display()
            );
            if outcome.stopped {
                ExitCode::from(INTERRUPTED)
            } else if outcome.failed.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(err) => failed("study", &err),
    }
}

fn soak(args: &SoakArgs, format: LogFormat) -> ExitCode {
    let mut plan = SoakPlan::new(args).unwrap_or_else(|err| refuse("soak", err));
    plan.launch.log_format = format.into();
    let run = || -> anyhow::Result<bool> {
        let launch_log = plan.run().launch_log();
        let logs = plan.run().logs();
        std::fs::create_dir_all(&logs)
            .map_err(|e| anyhow::anyhow!("creating {}: {e}", logs.display()))?;
        init_logging(&launch_log, format)?;
        let stop = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
            signal_hook::flag::register(signal, Arc::clone(&stop))?;
        }
        Ok(Soak::new(plan.clone()).run(&stop)?.passed)
    };
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(err) => failed("soak", &err),
    }
}

/// Reports an error that stopped `subcommand` and gives exit status 1.
fn failed(subcommand: &str, err: &anyhow::Error) -> ExitCode {
    if tracing::dispatcher::has_been_set() {
        tracing::error!("{err:#}");
    } else {
        eprintln!("sacnav {subcommand}: {err:#}");
    }
    ExitCode::FAILURE
}
