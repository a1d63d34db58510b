//! The report's steps of a training run, each one `sacnav-report` process.

use std::ffi::OsString;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;

use rustix::process::{Pid, setpriority_process};

use crate::Interrupts;
use crate::supervised::append;

/// How often a running step is looked at.
const POLL: Duration = Duration::from_millis(100);
/// The niceness of held-out evaluations made while the run trains.
const BACKGROUND_NICE: i32 = 10;

/// One `sacnav-report` invocation.
#[derive(Debug, Clone)]
pub struct ReportStep {
    program: PathBuf,
    args: Vec<OsString>,
}

/// How a step that was waited for ended.
#[derive(Debug)]
pub enum StepEnd {
    /// It exited.
    Exited(ExitStatus),
    /// A second interrupt came; it was killed.
    Aborted,
}

impl StepEnd {
    /// Whether it exited with status 0.
    pub fn succeeded(&self) -> bool {
        matches!(self, Self::Exited(status) if status.success())
    }
}

impl ReportStep {
    /// `sacnav-report` of `bin_dir` with `args`.
    pub fn new(bin_dir: &Path, args: &[&str]) -> Self {
        Self {
            program: bin_dir.join("sacnav-report"),
            args: args.iter().map(OsString::from).collect(),
        }
    }

    /// `sacnav-report STEP --split SPLIT --episodes-per-floor N --dir DIR [--config FILE]`:
    /// an evaluation step (`heldout`, `final`) of the run in `dir`.
    pub fn evaluation(
        bin_dir: &Path,
        step: &str,
        split: &str,
        episodes_per_floor: u32,
        dir: &Path,
        config: Option<&Path>,
    ) -> Self {
        let episodes = episodes_per_floor.to_string();
        Self::new(
            bin_dir,
            &[
                step,
                "--split",
                split,
                "--episodes-per-floor",
                &episodes,
                "--dir",
            ],
        )
        .arg(dir)
        .config(config)
    }

    /// Appends one more argument.
    pub fn arg(mut self, arg: impl Into<OsString>) -> Self {
        self.args.push(arg.into());
        self
    }

    /// Appends `--config FILE` when there is one.
    pub fn config(mut self, config: Option<&Path>) -> Self {
        if let Some(config) = config {
            self.args.push("--config".into());
            self.args.push(config.as_os_str().to_os_string());
        }
        self
    }

    fn command(&self) -> Command {
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args).stdin(Stdio::null());
        cmd
    }

    /// Starts it at low priority beside the training, its output appended to `out` and its
    /// errors to `log`.
    ///
    /// # Errors
    /// When a file cannot be opened or the program cannot be started.
    pub fn start_in_background(&self, out: &Path, log: &Path) -> std::io::Result<Child> {
        let child = self
            .command()
            .stdout(append(out)?)
            .stderr(append(log)?)
            .spawn()?;
        // Best effort: at worst it runs at the training's own priority.
        let _ = setpriority_process(Some(Pid::from_child(&child)), BACKGROUND_NICE);
        Ok(child)
    }

    /// Runs it to its end with its output on this terminal (and appended to `tee` when
    /// given) and its errors appended to `log` when given, else on this terminal; a second
    /// interrupt kills it.
    ///
    /// # Errors
    /// When a file cannot be opened or the program cannot be started.
    pub fn run(
        &self,
        tee: Option<&Path>,
        log: Option<&Path>,
        interrupts: &Interrupts,
    ) -> std::io::Result<StepEnd> {
        let mut cmd = self.command();
        if let Some(log) = log {
            cmd.stderr(append(log)?);
        }
        if tee.is_some() {
            cmd.stdout(Stdio::piped());
        }
        let mut child = cmd.spawn()?;
        let copier = match (tee, child.stdout.take()) {
            (Some(path), Some(stdout)) => {
                let mut file = append(path)?;
                Some(std::thread::spawn(move || {
                    for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                        println!("{line}");
                        let _ = writeln!(file, "{line}");
                    }
                }))
            }
            _ => None,
        };
        let end = wait(&mut child, interrupts);
        if let Some(copier) = copier {
            let _ = copier.join();
        }
        end
    }
}

/// Waits for `child`, killing it on a second interrupt.
///
/// # Errors
/// When it cannot be waited for.
pub fn wait(child: &mut Child, interrupts: &Interrupts) -> std::io::Result<StepEnd> {
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(StepEnd::Exited(status));
        }
        if interrupts.abort() {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(StepEnd::Aborted);
        }
        std::thread::sleep(POLL);
    }
}
