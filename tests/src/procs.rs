//! Child processes of a test: spawned from the workspace's built binaries, killed on drop.

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Path of a workspace binary built in the same profile as the running test or tool.
///
/// # Panics
/// If the binary is missing: build it first (`cargo build --release --bins`).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("current executable path");
    let mut dir = exe.parent().expect("executable directory").to_path_buf();
    if dir.ends_with("deps") {
        dir.pop();
    }
    let path = dir.join(name);
    assert!(
        path.is_file(),
        "{} is missing: run `cargo build --release --bins` first",
        path.display()
    );
    path
}

/// A supervised child process; SIGKILLed and reaped when dropped.
#[derive(Debug)]
pub struct Proc {
    name: String,
    child: Option<Child>,
}

impl Proc {
    /// Starts `command` with stdout captured and stderr inherited.
    pub fn spawn(name: &str, command: &mut Command) -> std::io::Result<Self> {
        let child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .spawn()?;
        Ok(Self {
            name: name.to_string(),
            child: Some(child),
        })
    }

    /// Process id.
    pub fn pid(&self) -> i32 {
        self.child.as_ref().map_or(0, |c| c.id() as i32)
    }

    /// Sends `signal` (e.g. `libc::SIGKILL`).
    pub fn signal(&self, signal: i32) {
        if let Some(c) = &self.child {
            // SAFETY: kill(2) on our own child's pid; it has not been reaped yet.
            unsafe { libc::kill(c.id() as i32, signal) };
        }
    }

    /// Whether it is still running.
    pub fn is_running(&mut self) -> bool {
        self.child
            .as_mut()
            .is_some_and(|c| matches!(c.try_wait(), Ok(None)))
    }

    /// Waits up to `timeout` for it to exit, returning its status and stdout.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<(ExitStatus, String)> {
        let deadline = Instant::now() + timeout;
        let child = self.child.as_mut()?;
        loop {
            match child.try_wait() {
                Ok(Some(_)) => break,
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                _ => return None,
            }
        }
        let child = self.child.take()?;
        let out = child.wait_with_output().ok()?;
        Some((
            out.status,
            String::from_utf8_lossy(&out.stdout).into_owned(),
        ))
    }

    /// Waits up to `timeout` for it to exit and returns its stdout; an error if it is still
    /// running then ("NAME hung") or exited unsuccessfully ("NAME failed: STDOUT").
    pub fn wait_success(&mut self, timeout: Duration) -> anyhow::Result<String> {
        let (status, out) = self
            .wait_timeout(timeout)
            .ok_or_else(|| anyhow::anyhow!("{} hung", self.name))?;
        anyhow::ensure!(status.success(), "{} failed ({status}): {out}", self.name);
        Ok(out)
    }

    /// SIGTERM, then the exit status and stdout (SIGKILL after `timeout`).
    pub fn stop(&mut self, timeout: Duration) -> Option<(ExitStatus, String)> {
        self.signal(libc::SIGTERM);
        let result = self.wait_timeout(timeout);
        if result.is_none() {
            eprintln!("{} ignored SIGTERM for {timeout:?}; killing it", self.name);
        }
        result
    }

    /// SIGKILL and reap.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}
