//! `sacnav train`: a launch with the learner, held-out evaluations while it trains, then the
//! final evaluation and the report.

use std::path::PathBuf;
use std::process::Child;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use sacnav_shared::{RunDir, newest_intact_checkpoint};
use tracing::{error, info, warn};

use crate::report_step::wait;
use crate::{
    EvalSchedule, Interrupts, LaunchArgs, LaunchError, LaunchPlan, LaunchPlanError, Launcher,
    Outcome, ReportStep, StepEnd, TrainArgs,
};

/// How often the training is looked at.
const TICK: Duration = Duration::from_secs(1);

/// A training command line that cannot start.
#[derive(Debug, thiserror::Error)]
pub enum TrainPlanError {
    /// The directory holds an earlier run.
    #[error("{0} already holds a run; give a new --dir (or remove it)")]
    DirHoldsRun(PathBuf),
    /// The launch it makes is refused.
    #[error(transparent)]
    Launch(#[from] LaunchPlanError),
}

/// Why a training run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A folder of the run could not be made.
    #[error("creating {path}: {source}")]
    Dir {
        /// The folder.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A report step could not be started or waited for.
    #[error("sacnav-report {step}: {source}")]
    Step {
        /// The step.
        step: &'static str,
        /// What failed.
        source: std::io::Error,
    },
    /// The launcher's thread could not be started.
    #[error("starting the launcher: {0}")]
    Thread(std::io::Error),
    /// The launcher could not prepare the run directory.
    #[error(transparent)]
    Launch(#[from] LaunchError),
}

/// How a training run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainOutcome {
    /// The report is written.
    Reported,
    /// The run or a report step failed.
    Failed,
    /// A second interrupt skipped the rest.
    Interrupted,
}

/// A training run, checked.
#[derive(Debug, Clone)]
pub struct TrainPlan {
    /// The launch it runs.
    pub launch: LaunchPlan,
    /// How long it trains.
    pub total: Duration,
    /// Held-out evaluations while training.
    pub evals: u32,
    /// Episodes per validation floor for each.
    pub heldout_episodes: u32,
    /// Episodes per test floor for the final table.
    pub final_episodes: u32,
}

impl TrainPlan {
    /// Checks `args`: the launch they make, and a run directory that is new or empty.
    ///
    /// # Errors
    /// [`TrainPlanError`] naming what is wrong.
    pub fn new(args: &TrainArgs) -> Result<Self, TrainPlanError> {
        let total = Duration::from_secs(args.seconds.unwrap_or(args.minutes * 60));
        let launch = LaunchPlan::new(&LaunchArgs::learning(
            args.dir.clone(),
            args.config.clone(),
            args.collectors,
            args.envs,
            total.as_secs(),
            args.bin_dir.clone(),
        ))?;
        let root = launch.run.root();
        if std::fs::read_dir(root).is_ok_and(|mut entries| entries.next().is_some()) {
            return Err(TrainPlanError::DirHoldsRun(args.dir.clone()));
        }
        Ok(Self {
            launch,
            total,
            evals: args.evals,
            heldout_episodes: args.heldout_episodes,
            final_episodes: args.final_episodes,
        })
    }

    /// The run directory.
    pub fn run(&self) -> &RunDir {
        &self.launch.run
    }

    /// Makes the run directory with its `logs/` and `report/` folders.
    ///
    /// # Errors
    /// [`TrainError::Dir`] when one cannot be made.
    pub fn create_dirs(&self) -> Result<(), TrainError> {
        for path in [self.run().logs(), self.run().report()] {
            std::fs::create_dir_all(&path).map_err(|source| TrainError::Dir { path, source })?;
        }
        Ok(())
    }
}

/// The checkpoint to evaluate: the newest intact one of `run`.
fn newest_intact(run: &RunDir) -> Option<PathBuf> {
    newest_intact_checkpoint(&run.checkpoints()).ok()?.newest
}

/// A training run and its report.
#[derive(Debug)]
pub struct Trainer {
    plan: TrainPlan,
    evals_done: u32,
    last_evaluated: Option<PathBuf>,
}

impl Trainer {
    /// The run of `plan`.
    pub fn new(plan: TrainPlan) -> Self {
        Self {
            plan,
            evals_done: 0,
            last_evaluated: None,
        }
    }

    /// Trains (stopping early when `stop` is set: the first interrupt), evaluates and reports;
    /// a second interrupt (`interrupts`) skips what is left.
    ///
    /// # Errors
    /// [`TrainError`] when a step cannot be started at all.
    pub fn run(
        mut self,
        stop: Arc<AtomicBool>,
        interrupts: &Interrupts,
    ) -> Result<TrainOutcome, TrainError> {
        let _span = tracing::info_span!("train").entered();
        let plan = self.plan.clone();
        let run = plan.run().clone();
        let bin = plan.launch.bin_dir.clone();
        let config = plan.launch.config.clone();
        // The report's plots need a font: find out now, not after the training.
        let font = ReportStep::new(&bin, &["check-font"]);
        let checked = font
            .run(None, None, interrupts)
            .map_err(|source| TrainError::Step {
                step: "check-font",
                source,
            })?;
        if !checked.succeeded() {
            return Ok(TrainOutcome::Failed);
        }
        info!(
            "training for {} s in {} ({} collector(s) of {} environments)",
            plan.total.as_secs(),
            run.root().display(),
            plan.launch.collectors,
            plan.launch.envs
        );
        let launcher = Launcher::new(plan.launch.clone())?;
        let launch = std::thread::Builder::new()
            .name("launch".into())
            .spawn(move || launcher.run(&stop))
            .map_err(TrainError::Thread)?;

        let heldout_log = run.process_log("heldout");
        let heldout_out = run.process_out("heldout");
        let heldout = ReportStep::evaluation(
            &bin,
            "heldout",
            "validation",
            plan.heldout_episodes,
            run.root(),
            config.as_deref(),
        );
        let sample = ReportStep::new(&bin, &["sample", "--dir"]).arg(run.root());
        let mut schedule = EvalSchedule::new(plan.total, plan.evals);
        let began = Instant::now();
        let mut eval: Option<Child> = None;
        while !launch.is_finished() {
            std::thread::sleep(TICK);
            if interrupts.abort() {
                break;
            }
            let t = began.elapsed();
            if schedule.sample_due(t, run.status_json().is_file()) {
                // A sample that fails is only a missing point of the curve.
                let _ = sample.run(None, Some(&heldout_log), interrupts);
            }
            let idle = match eval.as_mut().map(Child::try_wait) {
                None | Some(Ok(Some(_)) | Err(_)) => true,
                Some(Ok(None)) => false,
            };
            if schedule.eval_due(t, idle)
                && let Some(ckpt) = newest_intact(&run)
                && self.last_evaluated.as_ref() != Some(&ckpt)
            {
                let step = heldout.clone().arg("--threads").arg("1");
                eval = Some(
                    step.start_in_background(&heldout_out, &heldout_log)
                        .map_err(|source| TrainError::Step {
                            step: "heldout",
                            source,
                        })?,
                );
                self.last_evaluated = Some(ckpt);
                self.evals_done += 1;
            }
        }
        // The launcher stops on its own (its time is up) or on the first interrupt.
        let launched = launch.join();
        if let Some(mut child) = eval.take() {
            let end = wait(&mut child, interrupts).map_err(|source| TrainError::Step {
                step: "heldout",
                source,
            })?;
            if matches!(end, StepEnd::Exited(status) if !status.success()) {
                warn!(
                    "a held-out evaluation failed; see {}",
                    heldout_log.display()
                );
            }
        }
        if interrupts.abort() {
            return Ok(TrainOutcome::Interrupted);
        }
        if let Ok(Err(err)) = &launched {
            error!("{err}");
        }
        if !matches!(launched, Ok(Ok(Outcome::Succeeded))) {
            error!(
                "the run failed (the launcher stopped it); see {}",
                run.launch_log().display()
            );
            return Ok(TrainOutcome::Failed);
        }
        self.report(&heldout, &sample, interrupts)
    }

    /// The steps after the training: the last progress sample, a held-out evaluation of the
    /// final checkpoint, the final table and the report.
    fn report(
        &mut self,
        heldout: &ReportStep,
        sample: &ReportStep,
        interrupts: &Interrupts,
    ) -> Result<TrainOutcome, TrainError> {
        let run = self.plan.run().clone();
        let bin = self.plan.launch.bin_dir.clone();
        let config = self.plan.launch.config.clone();
        let step_error = |step: &'static str| move |source| TrainError::Step { step, source };
        let mut steps: Vec<(&'static str, ReportStep, Option<PathBuf>)> = Vec::new();
        if !sample
            .run(None, None, interrupts)
            .map_err(step_error("sample"))?
            .succeeded()
        {
            return Ok(ended(interrupts));
        }
        let Some(ckpt) = newest_intact(&run) else {
            error!(
                "the learner left no checkpoint; see {}",
                run.process_log("learner").display()
            );
            return Ok(TrainOutcome::Failed);
        };
        if self.last_evaluated.as_ref() != Some(&ckpt) {
            info!("held-out evaluation of the final checkpoint");
            steps.push(("heldout", heldout.clone(), Some(run.process_out("heldout"))));
            self.evals_done += 1;
        }
        let final_step = ReportStep::evaluation(
            &bin,
            "final",
            "test",
            self.plan.final_episodes,
            run.root(),
            config.as_deref(),
        );
        steps.push(("final", final_step, None));
        steps.push((
            "build",
            ReportStep::new(&bin, &["build", "--dir"]).arg(run.root()),
            None,
        ));
        for (name, step, tee) in steps {
            if name == "final" {
                info!("final evaluation: the learned policy and the baselines on the test split");
            }
            let end = step
                .run(tee.as_deref(), None, interrupts)
                .map_err(step_error(name))?;
            if !end.succeeded() {
                return Ok(ended(interrupts));
            }
        }
        info!(
            "{} held-out evaluations; the report: {}",
            self.evals_done,
            run.report_index().display()
        );
        Ok(TrainOutcome::Reported)
    }
}

/// The outcome when a step did not succeed: interrupted, or failed.
fn ended(interrupts: &Interrupts) -> TrainOutcome {
    if interrupts.abort() {
        TrainOutcome::Interrupted
    } else {
        TrainOutcome::Failed
    }
}
