//! `sacnav soak`: the learning loop under `sacnav launch` while processes are SIGKILLed on a
//! schedule, then the checks of what is left (see [`crate::SOAK_HELP`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rustix::process::{Pid, Signal, kill_process};
use sacnav_learner::{LearnerStart, TrainMetrics};
use sacnav_replay::clean_run_dir;
use sacnav_shared::{RunDir, RunIpc, SplitMix64, newest_intact_checkpoint, write_atomic};
use sacnav_store::verify_run_dir;
use tracing::{error, info, warn};

use crate::json_tail::last_record;
use crate::soak_plan::WATCHED;
use crate::{
    KillSchedule, Kills, LaunchError, Launcher, MemoryAtBothEnds, MemoryWatch, Outcome,
    ProcessMemory, ProcessRole, RestartCounts, RunStatus, SoakPlan, SoakReport, Victim,
    learner_resumed_and_grew,
};

/// How often the soak looks at the run.
const TICK: Duration = Duration::from_secs(1);
/// How often the watched processes' memory is sampled, in seconds.
const SAMPLE_EVERY_S: u64 = 5;
/// How often progress is logged, in seconds.
const PROGRESS_EVERY_S: u64 = 30;

/// Why a soak could not run or report.
#[derive(Debug, thiserror::Error)]
pub enum SoakError {
    /// The launcher could not prepare the run directory.
    #[error(transparent)]
    Launch(#[from] LaunchError),
    /// The launcher's thread could not be started.
    #[error("starting the launcher: {0}")]
    Thread(std::io::Error),
    /// The report could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The report's path.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
}

/// A soak run.
#[derive(Debug)]
pub struct Soak {
    plan: SoakPlan,
}

/// What the fault loop did.
#[derive(Debug, Default)]
struct Faults {
    kills: Kills,
    stopped_early: Option<String>,
    shm_dir: Option<PathBuf>,
    memory_start: Option<Vec<ProcessMemory>>,
}

impl Soak {
    /// The soak of `plan`.
    pub fn new(plan: SoakPlan) -> Self {
        Self { plan }
    }

    /// Runs the soak (ending early when `stop` is set), stops the run, checks it and writes
    /// `DIR/soak.json`.
    ///
    /// # Errors
    /// [`SoakError`] when the run cannot start or the report cannot be written; a failed
    /// check is in the report, not an error.
    pub fn run(&self, stop: &AtomicBool) -> Result<SoakReport, SoakError> {
        let _span = tracing::info_span!("soak").entered();
        let plan = &self.plan;
        let run = plan.run().clone();
        let launcher = Launcher::new(plan.launch.clone())?;
        let restarts = launcher.restart_counts();
        let launcher_stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&launcher_stop);
        let launch = std::thread::Builder::new()
            .name("launcher".into())
            .spawn(move || launcher.run(&flag))
            .map_err(SoakError::Thread)?;
        info!(
            "soaking {} for {} s: a collector killed every {} s, the replay every {} s, the learner every {} s",
            run.root().display(),
            plan.total.as_secs(),
            plan.collector_every,
            plan.replay_every,
            plan.learner_every
        );
        let mut watches: Vec<MemoryWatch> = WATCHED
            .iter()
            .map(|name| MemoryWatch::new(*name, plan.memory_from_s()))
            .collect();
        let began = Instant::now();
        let faults = self.fault_loop(&run, stop, &launch, &mut watches, &restarts, began);
        let end_s = began.elapsed().as_secs();
        let memory_end: Vec<ProcessMemory> = WATCHED
            .iter()
            .zip(&mut watches)
            .map(|(name, watch)| {
                let pid = pid_of(&run, name);
                let memory = pid.and_then(ProcessMemory::of);
                watch.sample(end_s, pid, memory);
                watch.finish();
                memory.unwrap_or_default()
            })
            .collect();

        info!("stopping");
        launcher_stop.store(true, Ordering::Relaxed);
        let launched = match launch.join() {
            Ok(Ok(outcome)) => outcome == Outcome::Succeeded,
            Ok(Err(err)) => {
                error!("the launcher failed: {err}");
                false
            }
            Err(_) => {
                error!("the launcher's thread panicked");
                false
            }
        };
        let report = self.judge(&run, faults, &watches, &memory_end, &restarts, launched);
        let json = serde_json::to_string(&report).map_err(|e| SoakError::Write {
            path: run.soak_json(),
            source: std::io::Error::other(e),
        })?;
        write_atomic(&run.soak_json(), format!("{json}\n").as_bytes()).map_err(|source| {
            SoakError::Write {
                path: run.soak_json(),
                source,
            }
        })?;
        println!("{json}");
        if report.passed {
            info!("passed; the figures are in {}", run.soak_json().display());
        } else {
            error!(
                "FAILED: {}{}; see {}",
                report.failures().join(", "),
                report
                    .stopped_early
                    .as_ref()
                    .map_or_else(String::new, |why| format!(" ({why})")),
                run.logs().display()
            );
        }
        Ok(report)
    }

    /// Kills on schedule and samples memory until the soak's time is up, `stop` is set or
    /// the launcher has ended.
    fn fault_loop(
        &self,
        run: &RunDir,
        stop: &AtomicBool,
        launch: &JoinHandle<Result<Outcome, LaunchError>>,
        watches: &mut [MemoryWatch],
        restarts: &RestartCounts,
        began: Instant,
    ) -> Faults {
        let plan = &self.plan;
        let total_s = plan.total.as_secs();
        let mut schedule = KillSchedule::new(
            total_s,
            plan.collector_every,
            plan.replay_every,
            plan.learner_every,
        );
        let mut rng = SplitMix64::new(plan.seed);
        let victims = u64::from(plan.launch.collectors.saturating_sub(1)).max(1);
        let mut faults = Faults::default();
        let (mut next_sample, mut next_progress) = (0, PROGRESS_EVERY_S);
        loop {
            std::thread::sleep(TICK);
            let t = began.elapsed().as_secs();
            if t >= total_s {
                break;
            }
            if stop.load(Ordering::Relaxed) {
                faults.stopped_early = Some(format!("interrupted after {t} s"));
                break;
            }
            if launch.is_finished() {
                faults.stopped_early = Some(format!("the launcher ended after {t} s"));
                break;
            }
            if faults.shm_dir.is_none() && run.shards().is_symlink() {
                faults.shm_dir = std::fs::canonicalize(run.shards()).ok();
            }
            // The newest checkpoint's update count, when the learner's kill was due and ready.
            let mut checkpoint = None;
            let due = schedule.due(t, || {
                checkpoint = checkpoint_past_learner_start(run);
                checkpoint.is_some()
            });
            for victim in due {
                match victim {
                    Victim::Collector => {
                        let i = 1 + rng.next_u64() % victims;
                        if kill(run, &ProcessRole::Collector(i as u32).file_name()) {
                            faults.kills.collector += 1;
                        }
                    }
                    Victim::Replay => {
                        if kill(run, "replay") {
                            faults.kills.replay += 1;
                            info!("killed the replay ({t} s)");
                        }
                    }
                    Victim::Learner => {
                        if kill(run, "learner") {
                            faults.kills.learner += 1;
                            info!(
                                "killed the learner ({t} s, newest checkpoint at {} updates)",
                                checkpoint.unwrap_or_default()
                            );
                        }
                    }
                }
            }
            if t >= next_sample {
                for (name, watch) in WATCHED.iter().zip(watches.iter_mut()) {
                    let pid = pid_of(run, name);
                    watch.sample(t, pid, pid.and_then(ProcessMemory::of));
                }
                next_sample = t + SAMPLE_EVERY_S;
            }
            if faults.memory_start.is_none() && t >= plan.memory_from_s() {
                let start: Vec<ProcessMemory> = WATCHED
                    .iter()
                    .map(|name| {
                        pid_of(run, name)
                            .and_then(ProcessMemory::of)
                            .unwrap_or_default()
                    })
                    .collect();
                let figures: Vec<String> = WATCHED
                    .iter()
                    .zip(&start)
                    .map(|(name, m)| format!("{name} {} / {}", m.rss_kib, m.anon_kib))
                    .collect();
                info!(
                    "memory at {t} s (resident / anonymous KiB): {}",
                    figures.join(", ")
                );
                faults.memory_start = Some(start);
            }
            if t >= next_progress {
                let status =
                    RunStatus::read(run, false, true).line(t, false, true, restarts.total());
                let k = faults.kills;
                info!(
                    "{t} s: kills collector {} replay {} learner {} | {status}",
                    k.collector, k.replay, k.learner
                );
                next_progress = t + PROGRESS_EVERY_S;
            }
        }
        faults
    }

    /// The end-of-run checks.
    fn judge(
        &self,
        run: &RunDir,
        faults: Faults,
        watches: &[MemoryWatch],
        memory_end: &[ProcessMemory],
        restarts: &RestartCounts,
        launched: bool,
    ) -> SoakReport {
        let dir = run.root();
        let verify = verify_run_dir(dir);
        if let Err(err) = &verify {
            error!("verify: {err}");
        }
        let (frames, bad_frames, verify_clean) = match &verify {
            Ok(v) => (
                v.frames,
                Some(v.bad_frames),
                v.is_clean() && v.bad_frames == 0,
            ),
            Err(_) => (0, None, false),
        };
        if let Ok(v) = &verify
            && !v.is_clean()
        {
            warn!("verify found problems: {:?}", v.problems_by_kind);
        }
        let starts = LearnerStart::read_all(&run.learner_starts()).unwrap_or_else(|err| {
            error!("reading the learner's starts: {err}");
            Vec::new()
        });
        let resumes: Vec<u64> = starts
            .iter()
            .filter(|s| s.resumed_from.is_some())
            .map(|s| s.updates)
            .collect();
        let learner_updates =
            last_record::<TrainMetrics>(&run.metrics_file()).map_or(0, |m| m.updates);
        let judged: Vec<_> = watches
            .iter()
            .flat_map(|w| w.judged().iter().cloned())
            .collect();
        for j in judged.iter().filter(|j| j.leaked) {
            warn!(
                "{} (pid {}) grew from {} to {} KiB resident ({} to {} KiB anonymous) between {} s and {} s",
                j.process,
                j.pid,
                j.rss_kib[0],
                j.rss_kib[1],
                j.anon_kib[0],
                j.anon_kib[1],
                j.from_s,
                j.to_s
            );
        }
        let memory_start = faults
            .memory_start
            .clone()
            .unwrap_or_else(|| memory_end.to_vec());
        let memory: BTreeMap<String, MemoryAtBothEnds> = WATCHED
            .iter()
            .zip(memory_start.iter().zip(memory_end))
            .map(|(name, (a, b))| ((*name).to_string(), MemoryAtBothEnds::of(*a, *b)))
            .collect();
        let replay_restarts = restarts.of(ProcessRole::Replay);
        let mut report = SoakReport {
            minutes: self.plan.total.as_secs_f64() / 60.0,
            kills: faults.kills,
            restarts: restarts.total(),
            replay_restarts,
            learner_updates,
            frames,
            bad_frames,
            memory_from_s: self.plan.memory_from_s(),
            memory,
            checks: BTreeMap::new(),
            stopped_early: faults.stopped_early.clone(),
            passed: false,
            learner_resumes: resumes.clone(),
            processes_judged: judged.clone(),
        };
        report.check("ran_to_the_end", faults.stopped_early.is_none());
        report.check("launcher_succeeded", launched);
        report.check("verify_clean", verify_clean);
        report.check(
            "replay_restarted_each_time",
            replay_restarts >= faults.kills.replay,
        );
        report.check(
            "learner_resumed_and_grew",
            learner_resumed_and_grew(&resumes, faults.kills.learner, learner_updates),
        );
        // Collector 0 lives throughout: at least it must have been judged.
        report.check(
            "no_process_grew_10_percent",
            judged.iter().any(|j| j.process == "collector-0") && !judged.iter().any(|j| j.leaked),
        );
        if let Err(err) = clean_run_dir(dir, false) {
            error!("cleaning the run: {err}");
        }
        let leftovers = RunIpc::for_dir(dir).map_or_else(
            |err| vec![PathBuf::from(err.to_string())],
            |ipc| ipc.leftover_files(),
        );
        for f in &leftovers {
            warn!("left after clean: {}", f.display());
        }
        let shm_gone = faults.shm_dir.as_deref().is_none_or(|d| !d.exists());
        report.check("nothing_left_in_dev_shm", leftovers.is_empty() && shm_gone);
        report
    }
}

/// The pid in the pid file of the launcher's process `name`, if it holds one.
fn pid_of(run: &RunDir, name: &str) -> Option<u32> {
    std::fs::read_to_string(run.pid_file(name))
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// Whether `pid` is a child of this process (the launcher runs in it): a pid file read just
/// as its process died and its pid went to another program must not get that one killed.
fn is_our_child(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|stat| {
            // "pid (comm) state ppid ...": comm may hold spaces and parentheses.
            let after = &stat[stat.rfind(')')? + 1..];
            after.split_whitespace().nth(1)?.parse::<u32>().ok()
        })
        .is_some_and(|ppid| ppid == std::process::id())
}

/// SIGKILLs the current process `name` of the run; whether there was one to kill.
fn kill(run: &RunDir, name: &str) -> bool {
    let Some(pid) = pid_of(run, name).filter(|&pid| is_our_child(pid)) else {
        return false;
    };
    let Some(target) = i32::try_from(pid).ok().and_then(Pid::from_raw) else {
        return false;
    };
    kill_process(target, Signal::KILL).is_ok()
}

/// The update count of the newest intact checkpoint when the running learner has recorded its
/// start and written that checkpoint past it; `None` otherwise.
fn checkpoint_past_learner_start(run: &RunDir) -> Option<u64> {
    let pid = pid_of(run, "learner")?;
    let starts = LearnerStart::read_all(&run.learner_starts()).unwrap_or_default();
    let start = starts.last().filter(|s| s.pid == pid)?;
    let newest = newest_intact_checkpoint(&run.checkpoints()).map_or(0, |found| found.updates());
    (newest > start.updates).then_some(newest)
}
