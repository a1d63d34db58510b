//! `sacnav launch`: starts a run's processes, restarts the ones that die, stops a crash loop,
//! prints the status every second and stops everything in order.

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sacnav_replay::clean_run_dir;
use sacnav_shared::LOG_FORMAT_ENV;
use tracing::{error, info, warn};

use crate::log_excerpt::{crash_excerpt, last_lines, read_log_tail};
use crate::supervised::append;
use crate::{
    LaunchPlan, ProcessRole, RestartCounts, RestartPolicy, RunStatus, Side, Spawn, SpawnError,
    Stdout, Supervised, Verdict, shutdown_order,
};

/// How long the replay gets to write its first status.
const REPLAY_START: Duration = Duration::from_secs(60);
/// How often the stop flag is looked at while waiting.
const TICK: Duration = Duration::from_millis(100);
/// The exit code with which a collector machine's export says the import refused its ids.
const EXPORT_REFUSED: i32 = 2;

/// Why a launch could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// A folder of the run directory could not be made.
    #[error("creating {path}: {source}")]
    Dir {
        /// The folder.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A process could not be started.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// It stored frames (on a collector machine: passed them on) and nothing gave up.
    Succeeded,
    /// A crash loop, a replay that did not start, refused ids, or no frame stored.
    Failed,
}

/// A run's supervisor on this machine.
#[derive(Debug)]
pub struct Launcher {
    plan: LaunchPlan,
    policy: RestartPolicy,
    procs: Vec<Supervised>,
    restarts: Arc<RestartCounts>,
    failed: bool,
}

impl Launcher {
    /// Makes the run directory with its `logs/` and `pids/` folders.
    ///
    /// # Errors
    /// [`LaunchError::Dir`] when one cannot be made.
    pub fn new(plan: LaunchPlan) -> Result<Self, LaunchError> {
        for path in [
            plan.run.root().to_path_buf(),
            plan.run.logs(),
            plan.run.pids(),
        ] {
            std::fs::create_dir_all(&path).map_err(|source| LaunchError::Dir { path, source })?;
        }
        Ok(Self {
            plan,
            policy: RestartPolicy::default(),
            procs: Vec::new(),
            restarts: Arc::default(),
            failed: false,
        })
    }

    /// The restarts it makes, counted while it runs.
    pub fn restart_counts(&self) -> Arc<RestartCounts> {
        Arc::clone(&self.restarts)
    }

    /// Runs until the plan's duration is over, `stop` is set (SIGINT, SIGTERM) or the run
    /// gives up, then stops every process in order and removes the run's shared-memory
    /// leftovers.
    ///
    /// # Errors
    /// [`LaunchError::Spawn`] when a process cannot be started at all (what had started is
    /// stopped first).
    pub fn run(mut self, stop: &AtomicBool) -> Result<Outcome, LaunchError> {
        let _span = tracing::info_span!("launch").entered();
        match self.start_all(stop) {
            Err(err) => {
                self.stop_all();
                return Err(err);
            }
            Ok(true) => self.supervise(stop),
            // The replay did not start: nothing else was.
            Ok(false) => {}
        }
        Ok(self.finish())
    }

    /// Starts the processes in order; `Ok(false)` when the replay did not start.
    fn start_all(&mut self, stop: &AtomicBool) -> Result<bool, LaunchError> {
        let plan = self.plan.clone();
        let dir = plan.run.root().display();
        match &plan.side {
            Side::Collectors { connect } => {
                let _ = std::fs::remove_file(plan.run.bridge_export_json());
                let pid = self.start(ProcessRole::Bridge)?;
                info!(
                    "bridge export running (pid {pid}): collector ids {} to {connect} (run {})",
                    plan.id_range(),
                    plan.run_name
                );
            }
            Side::Replay { listen } => {
                let _ = std::fs::remove_file(plan.run.status_json());
                let pid = self.start(ProcessRole::Replay)?;
                let up = self.replay_came_up(stop);
                if !up && stop.load(Ordering::Relaxed) {
                    info!("stopped before the replay came up");
                    return Ok(false);
                }
                if !up {
                    let log = plan.run.process_log("replay");
                    let tail = read_log_tail(&log);
                    error!(
                        "the replay did not start; its log ({}) ends with:\n{}",
                        log.display(),
                        indent(&last_lines(&tail, 5))
                    );
                    self.failed = true;
                    return Ok(false);
                }
                info!("replay running (pid {pid}) in {dir}");
                if let Some(listen) = listen {
                    let pid = self.start(ProcessRole::Bridge)?;
                    info!(
                        "bridge import running (pid {pid}) on {listen} (run {})",
                        plan.run_name
                    );
                }
            }
        }
        if plan.learner {
            let pid = self.start(ProcessRole::Learner)?;
            info!("learner running (pid {pid})");
        }
        for i in 0..plan.collectors {
            self.start(ProcessRole::Collector(i))?;
        }
        if plan.collectors == 0 {
            info!(
                "no collector of its own: the replay in {dir} takes frames from collectors \
                 started outside the launch"
            );
            return Ok(true);
        }
        info!(
            "{} collectors started (source {}, {} environment(s) each)",
            plan.collectors,
            plan.source.name(),
            plan.envs
        );
        Ok(true)
    }

    /// Waits until the replay has written its status, died, or been asked to stop.
    fn replay_came_up(&mut self, stop: &AtomicBool) -> bool {
        let status = self.plan.run.status_json();
        let deadline = Instant::now() + REPLAY_START;
        while Instant::now() < deadline && !stop.load(Ordering::Relaxed) {
            if status.is_file() {
                return true;
            }
            if self
                .find(ProcessRole::Replay)
                .is_none_or(|p| p.death().is_some())
            {
                return false;
            }
            std::thread::sleep(TICK);
        }
        status.is_file()
    }

    /// Starts `role` and returns its pid.
    fn start(&mut self, role: ProcessRole) -> Result<u32, SpawnError> {
        let spawn = self.spawn_of(role);
        let pid_file = self.plan.run.pid_file(&role.file_name());
        let p = Supervised::start(role, spawn, pid_file)?;
        let pid = p.pid();
        self.procs.push(p);
        Ok(pid)
    }

    fn find(&mut self, role: ProcessRole) -> Option<&mut Supervised> {
        self.procs.iter_mut().find(|p| p.role() == role)
    }

    /// The command line and outputs of `role`.
    fn spawn_of(&self, role: ProcessRole) -> Spawn {
        let plan = &self.plan;
        let name = role.file_name();
        let mut args: Vec<OsString> = Vec::new();
        let mut push = |items: &[&str]| args.extend(items.iter().map(OsString::from));
        let dir = plan.run.root().as_os_str().to_os_string();
        let (program, stdout) = match role {
            ProcessRole::Replay => {
                push(&["run", "--dir"]);
                ("sacnav-replay", Stdout::Inherit)
            }
            ProcessRole::Learner => {
                push(&["run", "--resume"]);
                args.extend(plan.budget.learner_args());
                args.push("--dir".into());
                ("sacnav-learner", Stdout::File(plan.run.process_out(&name)))
            }
            ProcessRole::Bridge => {
                match &plan.side {
                    Side::Replay { listen } => push(&[
                        "import",
                        "--listen",
                        listen.as_deref().unwrap_or_default(),
                        "--run",
                        &plan.run_name,
                    ]),
                    Side::Collectors { connect } => push(&[
                        "export",
                        "--connect",
                        connect,
                        "--run",
                        &plan.run_name,
                        "--ids",
                        &plan.id_range(),
                    ]),
                }
                if plan.plain_tcp {
                    push(&["--plain-tcp"]);
                }
                push(&["--dir"]);
                ("sacnav-bridge", Stdout::Inherit)
            }
            ProcessRole::Collector(i) => {
                let id = u64::from(plan.first_id) + u64::from(i) * u64::from(plan.envs);
                push(&[
                    "--source",
                    plan.source.name(),
                    "--id",
                    &id.to_string(),
                    "--envs",
                    &plan.envs.to_string(),
                    "--rate",
                    &plan.rate.to_string(),
                ]);
                if let Some(policy) = plan.policy {
                    push(&["--policy", policy.name()]);
                }
                push(&["--dir"]);
                ("sacnav-collector", Stdout::Log)
            }
        };
        args.push(dir);
        if let Some(config) = &plan.config {
            args.push("--config".into());
            args.push(config.as_os_str().to_os_string());
        }
        Spawn {
            program: plan.binary(program),
            args,
            log: plan.run.process_log(&name),
            stdout,
            env: vec![(LOG_FORMAT_ENV.into(), plan.log_format.name().into())],
        }
    }

    /// The supervision loop: every second, restarts what died (or gives up on a crash loop)
    /// and prints the status line.
    fn supervise(&mut self, stop: &AtomicBool) {
        let began = Instant::now();
        let collector_machine = self.plan.collector_machine();
        let mut next = began + Duration::from_secs(1);
        loop {
            while Instant::now() < next && !stop.load(Ordering::Relaxed) {
                std::thread::sleep(TICK.min(next.saturating_duration_since(Instant::now())));
            }
            if stop.load(Ordering::Relaxed) || !self.restart_the_dead() {
                return;
            }
            next += Duration::from_secs(1);
            let status = RunStatus::read(&self.plan.run, collector_machine, self.plan.learner);
            let line = status.line(
                began.elapsed().as_secs(),
                collector_machine,
                self.plan.learner,
                self.restarts.total(),
            );
            self.print_status(&line);
            if self.plan.duration.is_some_and(|d| began.elapsed() >= d) {
                return;
            }
        }
    }

    /// Prints the status line where the plan says.
    fn print_status(&self, line: &str) {
        let Some(path) = &self.plan.status_out else {
            println!("{line}");
            return;
        };
        let written = append(path).and_then(|mut f| writeln!(f, "{line}"));
        if let Err(err) = written {
            warn!("writing the status line to {}: {err}", path.display());
        }
    }

    /// Restarts every process that died; `false` when the run must stop instead (a crash
    /// loop, or a learner that has spent its budget).
    fn restart_the_dead(&mut self) -> bool {
        // The replay first: the others wait on it.
        let mut order: Vec<usize> = (0..self.procs.len()).collect();
        order.sort_by_key(|&i| match self.procs[i].role() {
            ProcessRole::Replay => 0,
            ProcessRole::Collector(_) => 1,
            ProcessRole::Learner => 2,
            ProcessRole::Bridge => 3,
        });
        for i in order {
            let policy = self.policy;
            let p = &mut self.procs[i];
            let Some(death) = p.death() else { continue };
            let role = p.role();
            let log = p.log().to_path_buf();
            if role == ProcessRole::Bridge
                && self.plan.collector_machine()
                && death.exit.is_code(EXPORT_REFUSED)
            {
                error!(
                    "the import refused this machine's collector ids; from the bridge's log ({}):\n{}",
                    log.display(),
                    indent(&last_lines(&read_log_tail(&log), 3))
                );
                self.failed = true;
                return false;
            }
            if role == ProcessRole::Learner && self.plan.budget.is_set() && death.exit.is_code(0) {
                // A learner with a budget exits cleanly once it has spent it: the run is done.
                info!("the learner has spent its budget; ending the run");
                return false;
            }
            if policy.on_death(&mut p.quick_deaths, death.exit, death.lived) == Verdict::CrashLoop {
                let excerpt = crash_excerpt(&read_log_tail(&log));
                let excerpt: Vec<&str> = excerpt.iter().map(String::as_str).collect();
                error!(
                    "{role} died {} times in a row within {}s of its start; stopping the run. From its log ({}):\n{}",
                    policy.limit,
                    policy.quick.as_secs(),
                    log.display(),
                    indent(&excerpt)
                );
                self.failed = true;
                return false;
            }
            self.restarts.record(role);
            warn!(
                "{role} (pid {}) died ({}); restarting it{}",
                death.pid,
                death.exit,
                role.restart_note()
            );
            if let Err(err) = p.restart() {
                error!("{err}; stopping the run");
                self.failed = true;
                return false;
            }
        }
        true
    }

    /// Stops every process, in shutdown order.
    fn stop_all(&mut self) {
        let order = shutdown_order(self.procs.iter().map(Supervised::role));
        for role in order {
            if let Some(p) = self.find(role) {
                let pid = p.pid();
                if p.stop() {
                    warn!(
                        "pid {pid} ({role}) ignored SIGTERM for {}s; killed it",
                        role.grace().as_secs()
                    );
                }
            }
        }
    }

    /// Stops everything, removes the shared-memory leftovers, reports, and says how it went.
    fn finish(mut self) -> Outcome {
        info!("stopping");
        self.stop_all();
        let plan = &self.plan;
        let dir = plan.run.root();
        if let Err(err) = clean_run_dir(dir, true) {
            error!("cleaning up the run's shared memory: {err}");
            self.failed = true;
        }
        let collector_machine = plan.collector_machine();
        let status = RunStatus::read(&plan.run, collector_machine, false);
        info!(
            "final: {} | restarts {}",
            status.pipeline_line(collector_machine),
            self.restarts.total()
        );
        let logs = plan.run.logs();
        if collector_machine {
            if status.export.as_ref().is_none_or(|e| e.frames == 0) {
                error!(
                    "the export passed on no frame; see the logs in {}",
                    logs.display()
                );
                self.failed = true;
            }
        } else {
            if status.replay.as_ref().is_none_or(|r| r.live_frames == 0) {
                error!(
                    "the run stored no frame; see the collectors' logs in {}",
                    logs.display()
                );
                self.failed = true;
            }
            info!(
                "check the run with: {} verify --dir {}",
                plan.binary("sacnav-replay").display(),
                dir.display()
            );
        }
        if self.failed {
            Outcome::Failed
        } else {
            Outcome::Succeeded
        }
    }
}

/// `lines` indented by four spaces, one a line.
fn indent(lines: &[&str]) -> String {
    lines
        .iter()
        .map(|l| format!("    {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}
