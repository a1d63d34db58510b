//! `sacnav study`: every run of a study trained to its budget and evaluated, the baselines on
//! the same episodes, then the tables; resumable at every step.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use sacnav_eval::{
    EpisodeSpec, EvalPolicyName, EvalReport, ProgressSample, append_json_line, episode_set,
    run_eval, run_eval_learned,
};
use sacnav_policy::{NavNetSpec, policy_bytes_from_checkpoint};
use sacnav_replay::clean_run_dir;
use sacnav_shared::{
    CheckpointDir, CollisionMode, Config, newest_intact_checkpoint, now_unix_s, write_atomic,
};
use tracing::{error, info, warn};

use crate::leftovers::kill_leftovers;
use crate::run_result::{RunResult, ScoreSummary};
use crate::study_event::StudyEvent;
use crate::study_layout::StudyLayout;
use crate::study_plan::{PlannedRun, StudyPlan};
use crate::study_table::{StudyTable, rater_files};
use crate::trained_run::TrainedRun;
use crate::{LaunchArgs, LaunchPlan, Launcher, Outcome, ProcessRole, SAMPLE_EVERY};

/// The baselines every study scores on its episodes, beside its arms.
pub const STUDY_BASELINES: [EvalPolicyName; 4] = [
    EvalPolicyName::Random,
    EvalPolicyName::Roomba,
    EvalPolicyName::Tgt,
    EvalPolicyName::Oracle,
];

/// How often a training is looked at.
const TICK: Duration = Duration::from_millis(250);

/// What a study cannot go on without.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A results file or folder could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The results folder holds another config's results.
    #[error(
        "{path} holds the results of another config of {what}; give another --results (or remove it)"
    )]
    Mismatch {
        /// The run, or `the baselines`.
        what: String,
        /// The config kept with those results.
        path: PathBuf,
    },
    /// A baseline could not be evaluated.
    #[error("evaluating the baseline {policy} ({mode} collisions): {source}")]
    Baseline {
        /// The baseline.
        policy: &'static str,
        /// The collision mode.
        mode: &'static str,
        /// Why.
        source: sacnav_eval::EvalError,
    },
}

/// How a run of a study ended this time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunEnd {
    /// Its result is written (now, or by an earlier study).
    Done,
    /// It failed; why.
    Failed(String),
    /// The study was stopped before it finished.
    Stopped,
}

/// How a study ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudyOutcome {
    /// Runs with a result.
    pub done: usize,
    /// Runs that failed, with why.
    pub failed: Vec<(String, String)>,
    /// Whether it was stopped.
    pub stopped: bool,
}

/// How each run of a study is launched and evaluated.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Runs trained at once.
    pub parallel: u32,
    /// Collector processes of each run.
    pub collectors: u32,
    /// Environments each collector steps.
    pub envs: u32,
    /// Threads of each evaluation.
    pub eval_threads: usize,
    /// Directory of the sacnav binaries (`None`: as `sacnav launch` finds them).
    pub bin_dir: Option<PathBuf>,
}

/// A study: its plan, where its files go and how its runs are launched.
#[derive(Debug)]
pub struct Study {
    plan: StudyPlan,
    layout: StudyLayout,
    options: StudyOptions,
    specs: Vec<EpisodeSpec>,
}

impl Study {
    /// The study of `plan`, its files in `layout`.
    pub fn new(plan: StudyPlan, layout: StudyLayout, options: StudyOptions) -> Self {
        let split = plan.eval.split.split();
        let floors = episode_set(split, 1, &plan.base.home).len().max(1);
        let per_floor = (plan.eval.episodes as usize).div_ceil(floors).max(1);
        let specs = episode_set(split, per_floor, &plan.base.home);
        Self {
            plan,
            layout,
            options,
            specs,
        }
    }

    /// Episodes of each evaluation (the study's count rounded up to whole floors).
    pub fn episodes(&self) -> usize {
        self.specs.len()
    }

    /// Runs every step not done yet: the baselines, then each unfinished run (`parallel` at
    /// once), then the tables of every finished run. `stop` ends the runs under way.
    ///
    /// # Errors
    /// [`StudyError`] when the results cannot be written or belong to another study.
    pub fn run(&self, stop: &AtomicBool) -> Result<StudyOutcome, StudyError> {
        self.check_results()?;
        self.baselines(stop)?;
        let pending: Vec<&PlannedRun> = self
            .plan
            .runs
            .iter()
            .filter(|r| RunResult::read(&self.layout.result_json(&r.name)).is_none())
            .collect();
        let finished = self.plan.runs.len() - pending.len();
        if finished > 0 {
            info!(
                "{finished} of {} runs finished before; {} to go",
                self.plan.runs.len(),
                pending.len()
            );
        }
        let next = AtomicUsize::new(0);
        let ends = Mutex::new(Vec::new());
        std::thread::scope(|scope| {
            for _ in 0..self.options.parallel.max(1) {
                scope.spawn(|| {
                    loop {
                        if stop.load(Ordering::Relaxed) {
                            break;
                        }
                        let Some(&run) = pending.get(next.fetch_add(1, Ordering::Relaxed)) else {
                            break;
                        };
                        let _span = tracing::info_span!("run", name = %run.name).entered();
                        let end = self.run_one(run, stop);
                        ends.lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner)
                            .push((run.name.clone(), end));
                    }
                });
            }
        });
        let ends = ends
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut outcome = StudyOutcome {
            done: finished,
            failed: Vec::new(),
            stopped: stop.load(Ordering::Relaxed),
        };
        for (name, end) in ends {
            match end {
                RunEnd::Done => outcome.done += 1,
                RunEnd::Failed(why) => outcome.failed.push((name, why)),
                RunEnd::Stopped => outcome.stopped = true,
            }
        }
        self.tables()?;
        Ok(outcome)
    }

    /// Writes the tables and figures of the runs finished so far, and nothing else; the
    /// runs done.
    ///
    /// # Errors
    /// [`StudyError`] when the results cannot be written or belong to another study.
    pub fn write_tables(&self) -> Result<usize, StudyError> {
        self.check_results()?;
        self.tables()?;
        Ok(self
            .plan
            .runs
            .iter()
            .filter(|r| RunResult::read(&self.layout.result_json(&r.name)).is_some())
            .count())
    }

    /// Refuses results made with another config of one of the runs or of the baselines, and
    /// keeps each run's config (and the base's) with the results. A kept config that reads
    /// as the same config is the same (a field added since, at its default, changes nothing).
    fn check_results(&self) -> Result<(), StudyError> {
        let keep = |path: PathBuf, config: &Config, what: String| -> Result<(), StudyError> {
            let text = config.to_toml();
            match std::fs::read_to_string(&path) {
                Ok(kept) if kept == text => Ok(()),
                Ok(kept)
                    if Config::from_toml(&kept, &path.display().to_string())
                        .is_ok_and(|k| &k == config) =>
                {
                    Ok(())
                }
                Ok(_) => Err(StudyError::Mismatch { what, path }),
                Err(_) => {
                    if let Some(dir) = path.parent() {
                        std::fs::create_dir_all(dir).map_err(|source| StudyError::Write {
                            path: dir.to_path_buf(),
                            source,
                        })?;
                    }
                    write_atomic(&path, text.as_bytes())
                        .map_err(|source| StudyError::Write { path, source })
                }
            }
        };
        keep(
            self.layout.baselines().join("config.toml"),
            &self.plan.base,
            "the baselines".into(),
        )?;
        for run in &self.plan.runs {
            keep(
                self.layout.result_config(&run.name),
                &run.config,
                format!("run {}", run.name),
            )?;
        }
        Ok(())
    }

    /// Evaluates each baseline with each collision mode, unless done before.
    fn baselines(&self, stop: &AtomicBool) -> Result<(), StudyError> {
        for policy in STUDY_BASELINES {
            for &mode in &self.plan.eval.collisions {
                let path = self.layout.baseline_json(policy.name(), mode);
                if read_report(&path).is_some() || stop.load(Ordering::Relaxed) {
                    continue;
                }
                let began = Instant::now();
                let config = with_collisions(&self.plan.base, mode);
                let results = run_eval(&config, policy, &self.specs, self.options.eval_threads)
                    .map_err(|source| StudyError::Baseline {
                        policy: policy.name(),
                        mode: mode.name(),
                        source,
                    })?;
                let report =
                    EvalReport::new(policy.name(), self.split_name(), mode.name(), &results);
                self.write_json(&path, &report)?;
                info!(
                    "baseline {} ({} collisions): SR {:.3}, SPL {:.3} on {} episodes in {:.0} s",
                    policy.name(),
                    mode.name(),
                    report.sr,
                    report.spl,
                    report.episodes,
                    began.elapsed().as_secs_f64()
                );
                self.log(
                    "",
                    "baselines",
                    &format!("{} {}", policy.name(), mode.name()),
                );
            }
        }
        Ok(())
    }

    /// Trains (unless trained before), evaluates (each mode not evaluated before) and
    /// writes the result of `run`.
    fn run_one(&self, run: &PlannedRun, stop: &AtomicBool) -> RunEnd {
        let name = &run.name;
        let trained = match TrainedRun::read(&self.layout.trained_json(name)) {
            Some(t) if CheckpointDir::new(&t.checkpoint).verify().is_ok() => {
                info!("trained before ({} updates); evaluating", t.updates);
                t
            }
            _ => match self.train(run, stop) {
                Ok(t) => t,
                Err(end) => return self.ended(run, end),
            },
        };
        let mut evals = std::collections::BTreeMap::new();
        for &mode in &self.plan.eval.collisions {
            if stop.load(Ordering::Relaxed) {
                return self.ended(run, RunEnd::Stopped);
            }
            let path = self.layout.eval_json(name, mode);
            let report = match read_report(&path) {
                Some(report) => report,
                None => match self.evaluate(run, &trained, mode) {
                    Ok(report) => {
                        if let Err(e) = self.write_json(&path, &report) {
                            return self.ended(run, RunEnd::Failed(e.to_string()));
                        }
                        self.log(name, "evaluated", mode.name());
                        report
                    }
                    Err(why) => return self.ended(run, RunEnd::Failed(why)),
                },
            };
            evals.insert(
                mode.name().to_string(),
                ScoreSummary {
                    episodes: report.episodes,
                    sr: report.sr,
                    spl: report.spl,
                },
            );
        }
        let progress = self.layout.training_progress(name);
        if progress.is_file()
            && let Err(e) = std::fs::read(&progress)
                .and_then(|b| write_atomic(&self.layout.result_progress(name), &b))
        {
            return self.ended(run, RunEnd::Failed(format!("keeping its progress: {e}")));
        }
        let result = RunResult {
            name: name.clone(),
            arm: run.arm.clone(),
            seed: run.seed,
            updates: trained.updates,
            env_steps: trained.env_steps,
            train_seconds: trained.seconds,
            sampled_per_stored: trained.sampled_per_stored,
            checkpoint: trained
                .checkpoint
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            evals,
            finished_unix_s: now_unix_s(),
        };
        if let Err(e) = self.write_json(&self.layout.result_json(name), &result) {
            return self.ended(run, RunEnd::Failed(e.to_string()));
        }
        let scores: Vec<String> = result
            .evals
            .iter()
            .map(|(mode, s)| format!("{mode}: SR {:.3}, SPL {:.3}", s.sr, s.spl))
            .collect();
        info!("done; {}", scores.join("; "));
        self.ended(run, RunEnd::Done)
    }

    /// Logs how `run` ended and gives it back.
    fn ended(&self, run: &PlannedRun, end: RunEnd) -> RunEnd {
        match &end {
            RunEnd::Done => self.log(&run.name, "done", ""),
            RunEnd::Failed(why) => {
                error!("failed: {why}");
                self.log(&run.name, "failed", why);
            }
            RunEnd::Stopped => {
                warn!("stopped before it finished");
                self.log(&run.name, "stopped", "");
            }
        }
        end
    }

    /// Trains `run` afresh in its run directory until the learner has spent the budget.
    fn train(&self, run: &PlannedRun, stop: &AtomicBool) -> Result<TrainedRun, RunEnd> {
        let name = &run.name;
        let dir = self.layout.run_dir(name);
        let root = dir.root().to_path_buf();
        // What an earlier, killed study left there goes first.
        let killed = kill_leftovers(&dir);
        if !killed.is_empty() {
            warn!(
                "stopped {} processes an earlier study left running",
                killed.len()
            );
        }
        if root.exists() {
            clean_run_dir(&root, false)
                .map_err(|e| RunEnd::Failed(format!("cleaning {}: {e}", root.display())))?;
            std::fs::remove_dir_all(&root)
                .map_err(|e| RunEnd::Failed(format!("removing {}: {e}", root.display())))?;
        }
        let config = self.layout.run_config(name);
        std::fs::create_dir_all(&root)
            .and_then(|()| write_atomic(&config, run.config.to_toml().as_bytes()))
            .map_err(|e| RunEnd::Failed(format!("writing {}: {e}", config.display())))?;
        let mut args = LaunchArgs::learning(
            root.clone(),
            Some(config),
            self.options.collectors,
            self.options.envs,
            0,
            self.options.bin_dir.clone(),
        );
        args.updates = self.plan.budget.updates;
        args.env_steps = self.plan.budget.env_steps;
        let mut plan = LaunchPlan::new(&args).map_err(|e| RunEnd::Failed(e.to_string()))?;
        plan.status_out = Some(dir.logs().join("status.txt"));
        let launcher = Launcher::new(plan).map_err(|e| RunEnd::Failed(e.to_string()))?;
        let restarts = launcher.restart_counts();
        self.log(name, "train", "");
        info!(
            "training to {} ({} collector(s) of {} environments) in {}",
            self.budget_text(),
            self.options.collectors,
            self.options.envs,
            root.display()
        );
        let began = Instant::now();
        let progress = self.layout.training_progress(name);
        let outcome = std::thread::scope(|scope| {
            let launch = scope.spawn(|| launcher.run(stop));
            let mut next_sample = Instant::now() + SAMPLE_EVERY;
            while !launch.is_finished() {
                std::thread::sleep(TICK);
                if Instant::now() >= next_sample {
                    next_sample += SAMPLE_EVERY;
                    sample(&dir, &progress);
                }
            }
            launch.join()
        });
        sample(&dir, &progress);
        let seconds = began.elapsed().as_secs_f64();
        // The shards are not needed past the training (a study's runs would fill memory).
        if let Err(e) = clean_run_dir(&root, false) {
            warn!("removing the run's store: {e}");
        }
        match outcome {
            Ok(Ok(Outcome::Succeeded)) => {}
            _ if stop.load(Ordering::Relaxed) => return Err(RunEnd::Stopped),
            Ok(Ok(Outcome::Failed)) => {
                return Err(RunEnd::Failed(format!(
                    "the launcher stopped the run; see {}",
                    dir.logs().display()
                )));
            }
            Ok(Err(e)) => return Err(RunEnd::Failed(e.to_string())),
            Err(_) => return Err(RunEnd::Failed("the launcher panicked".into())),
        }
        if stop.load(Ordering::Relaxed) {
            return Err(RunEnd::Stopped);
        }
        let checkpoint = newest_intact_checkpoint(&dir.checkpoints())
            .ok()
            .and_then(|c| c.newest)
            .ok_or_else(|| RunEnd::Failed("the learner left no intact checkpoint".into()))?;
        let updates = CheckpointDir::new(&checkpoint).updates().unwrap_or(0);
        let env_steps = ProgressSample::take(&dir).map_or(0, |s| s.frames);
        if !self.plan.budget.spent(updates, env_steps) {
            return Err(RunEnd::Failed(format!(
                "it ended at {updates} updates and {env_steps} environment steps, short of {}",
                self.budget_text()
            )));
        }
        let sampled_per_stored =
            crate::last_record::<sacnav_learner::TrainMetrics>(&dir.metrics_file())
                .filter(|m| m.inserted_steps > 0)
                .map(|m| m.sampled_steps as f64 / m.inserted_steps as f64);
        let trained = TrainedRun {
            checkpoint,
            updates,
            env_steps,
            seconds,
            restarts: restarts.of(ProcessRole::Learner),
            sampled_per_stored,
        };
        self.write_json(&self.layout.trained_json(name), &trained)
            .map_err(|e| RunEnd::Failed(e.to_string()))?;
        info!("trained: {updates} updates on {env_steps} environment steps in {seconds:.0} s");
        self.log(name, "trained", &format!("{updates} updates"));
        Ok(trained)
    }

    /// `run`'s checkpoint evaluated on the study's episodes with collisions `mode`.
    fn evaluate(
        &self,
        run: &PlannedRun,
        trained: &TrainedRun,
        mode: CollisionMode,
    ) -> Result<EvalReport, String> {
        let began = Instant::now();
        let config = with_collisions(&run.config, mode);
        let spec = NavNetSpec::from_config(&config);
        let record = policy_bytes_from_checkpoint(&spec, &trained.checkpoint)
            .map_err(|e| format!("loading {}: {e}", trained.checkpoint.display()))?;
        let results = run_eval_learned(&config, &record, &self.specs, self.options.eval_threads)
            .map_err(|e| format!("evaluating with {} collisions: {e}", mode.name()))?;
        let report = EvalReport::new(&run.arm, self.split_name(), mode.name(), &results);
        info!(
            "{} collisions: SR {:.3}, SPL {:.3} on {} episodes in {:.0} s",
            mode.name(),
            report.sr,
            report.spl,
            report.episodes,
            began.elapsed().as_secs_f64()
        );
        Ok(report)
    }

    /// Keeps with the results what people drove in the viewer on any of the study's run
    /// directories (`report/human/<split>-<mode>/<rater>.json`, the study's split and
    /// collision modes), so that the tables are made from the results alone. A rater's
    /// report with more episodes replaces a kept one with fewer.
    fn keep_raters(&self) -> Result<(), StudyError> {
        let split = self.plan.eval.split.name();
        for &mode in &self.plan.eval.collisions {
            let kept = self.layout.human(split, mode);
            for run in &self.plan.runs {
                let from = self.layout.run_dir(&run.name).human(split, mode.name());
                for (path, report) in rater_files(&from) {
                    let Some(name) = path.file_name() else {
                        continue;
                    };
                    let to = kept.join(name);
                    let have = read_report(&to).map_or(0, |r| r.outcomes.len());
                    if have >= report.outcomes.len() {
                        if have == report.outcomes.len()
                            && std::fs::read(&to).ok() != std::fs::read(&path).ok()
                        {
                            warn!(
                                "{} differs from the kept {} with as many episodes; the kept one stays",
                                path.display(),
                                to.display()
                            );
                        }
                        continue;
                    }
                    let bytes = match std::fs::read(&path) {
                        Ok(bytes) => bytes,
                        Err(e) => {
                            warn!("reading {}: {e}; not kept", path.display());
                            continue;
                        }
                    };
                    std::fs::create_dir_all(&kept).map_err(|source| StudyError::Write {
                        path: kept.clone(),
                        source,
                    })?;
                    write_atomic(&to, &bytes).map_err(|source| StudyError::Write {
                        path: to.clone(),
                        source,
                    })?;
                    info!(
                        "kept {} episodes of rater {} from {}",
                        report.outcomes.len(),
                        report.rater.as_deref().unwrap_or_default(),
                        path.display()
                    );
                }
            }
        }
        Ok(())
    }

    /// Writes the tables and figures of every finished run.
    fn tables(&self) -> Result<(), StudyError> {
        self.keep_raters()?;
        let table = StudyTable::build(&self.plan, &self.layout);
        self.write_json(&self.layout.table_json(), &table)?;
        let md = self.layout.table_md();
        write_atomic(&md, table.markdown().as_bytes())
            .map_err(|source| StudyError::Write { path: md, source })?;
        if let Err(e) = table.write_figures(&self.plan, &self.layout) {
            warn!("drawing the study's figures: {e}");
        }
        info!("tables: {}", self.layout.table_md().display());
        Ok(())
    }

    /// The split's name in reports.
    fn split_name(&self) -> &'static str {
        self.plan.eval.split.name()
    }

    /// The budget in words.
    fn budget_text(&self) -> String {
        match (self.plan.budget.updates, self.plan.budget.env_steps) {
            (Some(u), _) => format!("{u} updates"),
            (None, Some(s)) => format!("{s} environment steps"),
            (None, None) => "no budget".into(),
        }
    }

    /// `value` as pretty JSON at `path`, whole or not at all.
    fn write_json<T: serde::Serialize>(
        &self,
        path: &std::path::Path,
        value: &T,
    ) -> Result<(), StudyError> {
        let write = || -> std::io::Result<()> {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
            write_atomic(path, format!("{text}\n").as_bytes())
        };
        write().map_err(|source| StudyError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Appends a line to the study's log (a line that cannot be written is only warned of).
    fn log(&self, run: &str, event: &str, detail: &str) {
        let line = StudyEvent {
            unix_s: now_unix_s(),
            run: run.to_string(),
            event: event.to_string(),
            detail: detail.to_string(),
        };
        if let Err(e) = append_json_line(&self.layout.log(), &line) {
            warn!("writing the study's log: {e}");
        }
    }
}

/// A progress sample of `dir` appended to `path`, when the replay reports.
fn sample(dir: &sacnav_shared::RunDir, path: &std::path::Path) {
    if let Ok(s) = ProgressSample::take(dir)
        && let Err(e) = append_json_line(path, &s)
    {
        warn!("writing {}: {e}", path.display());
    }
}

/// The report at `path`, if there is a readable one.
pub(crate) fn read_report(path: &std::path::Path) -> Option<EvalReport> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

/// `config` with its collisions set to `mode`.
fn with_collisions(config: &Config, mode: CollisionMode) -> Config {
    let mut config = config.clone();
    config.sim.collision = mode;
    config
}
