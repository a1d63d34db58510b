//! One process under supervision: how to start it, its pid file, and its life so far.

use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rustix::process::{Pid, Signal, kill_process};

use crate::{Exit, ProcessRole};

/// How often a stopping process is checked.
const POLL: Duration = Duration::from_millis(100);

/// Where a process's standard output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stdout {
    /// The supervisor's own.
    Inherit,
    /// Appended to this file.
    File(PathBuf),
    /// Into its log, with its standard error.
    Log,
}

/// What starts a process: the program, its arguments and where its output goes.
#[derive(Debug, Clone)]
pub struct Spawn {
    /// The program.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<OsString>,
    /// Its standard error, appended.
    pub log: PathBuf,
    /// Its standard output.
    pub stdout: Stdout,
    /// Variables set in its environment (on top of the supervisor's).
    pub env: Vec<(OsString, OsString)>,
}

/// Why a process could not be started.
#[derive(Debug, thiserror::Error)]
#[error("starting {role} ({program}): {source}")]
pub struct SpawnError {
    /// The process.
    pub role: ProcessRole,
    /// Its program.
    pub program: PathBuf,
    /// What failed.
    pub source: std::io::Error,
}

/// A process the supervisor started, restarts and stops.
#[derive(Debug)]
pub struct Supervised {
    role: ProcessRole,
    spawn: Spawn,
    pid_file: PathBuf,
    child: Child,
    started: Instant,
    /// Deaths in a row soon after the start (see `RestartPolicy`).
    pub quick_deaths: u32,
}

/// An ended process: how, and how long after its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Death {
    /// Its pid.
    pub pid: u32,
    /// How it ended.
    pub exit: Exit,
    /// How long it ran.
    pub lived: Duration,
}

impl Supervised {
    /// Starts `spawn` as `role` and writes its pid to `pid_file`.
    ///
    /// # Errors
    /// [`SpawnError`] when its log cannot be opened or the program cannot be started.
    pub fn start(role: ProcessRole, spawn: Spawn, pid_file: PathBuf) -> Result<Self, SpawnError> {
        let child = launch(role, &spawn, &pid_file)?;
        Ok(Self {
            role,
            spawn,
            pid_file,
            child,
            started: Instant::now(),
            quick_deaths: 0,
        })
    }

    /// Which process it is.
    pub fn role(&self) -> ProcessRole {
        self.role
    }

    /// Its pid now.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Its log (standard error).
    pub fn log(&self) -> &Path {
        &self.spawn.log
    }

    /// How it ended, if it has (the process is reaped).
    pub fn death(&mut self) -> Option<Death> {
        match self.child.try_wait() {
            Ok(Some(status)) => Some(Death {
                pid: self.child.id(),
                exit: Exit::of(status),
                lived: self.started.elapsed(),
            }),
            Ok(None) => None,
            // Not ours to wait for any more (cannot happen for a child we hold): gone.
            Err(_) => Some(Death {
                pid: self.child.id(),
                exit: Exit::Code(-1),
                lived: self.started.elapsed(),
            }),
        }
    }

    /// Starts it again, as it was started first, and writes its new pid.
    ///
    /// # Errors
    /// [`SpawnError`] when it cannot be started.
    pub fn restart(&mut self) -> Result<(), SpawnError> {
        self.child = launch(self.role, &self.spawn, &self.pid_file)?;
        self.started = Instant::now();
        Ok(())
    }

    /// Stops it: SIGTERM, up to its role's grace period to exit, then SIGKILL; reaps it and
    /// removes its pid file. Returns whether it had to be killed.
    pub fn stop(&mut self) -> bool {
        let grace = self.role.grace();
        let mut killed = false;
        if self.death().is_none() {
            // It may exit between the check and the signal; then the signal finds no one.
            let _ = kill_process(Pid::from_child(&self.child), Signal::TERM);
            let deadline = Instant::now() + grace;
            while self.death().is_none() && Instant::now() < deadline {
                std::thread::sleep(POLL);
            }
            if self.death().is_none() {
                killed = true;
                let _ = self.child.kill();
                let _ = self.child.wait();
            }
        }
        let _ = std::fs::remove_file(&self.pid_file);
        killed
    }
}

/// Starts `spawn` as `role` in a process group of its own (a terminal's Ctrl-C reaches only
/// the supervisor, which stops everything in order) and writes its pid.
fn launch(role: ProcessRole, spawn: &Spawn, pid_file: &Path) -> Result<Child, SpawnError> {
    spawn_child(spawn, pid_file).map_err(|source| SpawnError {
        role,
        program: spawn.program.clone(),
        source,
    })
}

fn spawn_child(spawn: &Spawn, pid_file: &Path) -> std::io::Result<Child> {
    let log = append(&spawn.log)?;
    let stdout = match &spawn.stdout {
        Stdout::Inherit => Stdio::inherit(),
        Stdout::File(path) => append(path)?.into(),
        Stdout::Log => log.try_clone()?.into(),
    };
    let child = Command::new(&spawn.program)
        .args(&spawn.args)
        .envs(spawn.env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(log)
        .process_group(0)
        .spawn()?;
    sacnav_shared::write_atomic(pid_file, format!("{}\n", child.id()).as_bytes())?;
    Ok(child)
}

/// `path` opened for appending, created if needed (logs, a step's output).
pub(crate) fn append(path: &Path) -> std::io::Result<File> {
    OpenOptions::new().create(true).append(true).open(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(dir: &Path, script: &str) -> Spawn {
        Spawn {
            program: "sh".into(),
            args: vec!["-c".into(), script.into()],
            log: dir.join("p.log"),
            env: Vec::new(),
            stdout: Stdout::Log,
        }
    }

    #[test]
    fn a_process_is_started_restarted_and_its_death_seen_with_its_code() {
        let dir = tempfile::tempdir().expect("tempdir");
        let pid_file = dir.path().join("p.pid");
        let mut p = Supervised::start(
            ProcessRole::Collector(0),
            sh(dir.path(), "echo out; echo err >&2; exit 3"),
            pid_file.clone(),
        )
        .expect("start");
        let first = p.pid();
        let written: u32 = std::fs::read_to_string(&pid_file)
            .expect("pid file")
            .trim()
            .parse()
            .expect("pid");
        assert_eq!(written, first);
        let death = loop {
            if let Some(d) = p.death() {
                break d;
            }
            std::thread::sleep(POLL);
        };
        assert_eq!(death.exit, Exit::Code(3));
        assert_eq!(death.pid, first);
        p.restart().expect("restart");
        assert_ne!(p.pid(), first);
        while p.death().is_none() {
            std::thread::sleep(POLL);
        }
        let log = std::fs::read_to_string(dir.path().join("p.log")).expect("log");
        assert_eq!(log.matches("out\n").count(), 2, "{log}");
        assert_eq!(log.matches("err\n").count(), 2, "{log}");
        assert!(!p.stop(), "a dead process needs no kill");
        assert!(!pid_file.exists());
    }

    #[test]
    fn stop_terms_then_kills_a_process_that_ignores_sigterm() {
        let dir = tempfile::tempdir().expect("tempdir");
        let pid_file = dir.path().join("p.pid");
        // Stops on SIGTERM.
        let mut polite = Supervised::start(
            ProcessRole::Collector(1),
            sh(dir.path(), "exec sleep 30"),
            pid_file.clone(),
        )
        .expect("start");
        let began = Instant::now();
        assert!(!polite.stop());
        assert!(began.elapsed() < Duration::from_secs(5));
        // Ignores it: killed after the collector's 10 s grace.
        let mut stubborn = Supervised::start(
            ProcessRole::Collector(2),
            sh(dir.path(), "trap '' TERM; echo ready; exec sleep 60"),
            pid_file.clone(),
        )
        .expect("start");
        while !std::fs::read_to_string(dir.path().join("p.log"))
            .unwrap_or_default()
            .contains("ready")
        {
            std::thread::sleep(POLL);
        }
        let began = Instant::now();
        assert!(stubborn.stop(), "it ignored SIGTERM");
        let took = began.elapsed();
        assert!(took >= Duration::from_secs(10), "{took:?}");
        assert!(stubborn.death().is_some());
        assert!(!pid_file.exists());
    }
}
