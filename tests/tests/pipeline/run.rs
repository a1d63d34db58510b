//! A run directory in a temp dir with the tests' small config, and its processes.

use std::collections::HashMap;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use sacnav_shared::Config;
use sacnav_store::{UnrollSummary, committed_unrolls};
use sacnav_tests::{Proc, bin, read_status};

/// A small layout keeps the test's memory and CPU modest; capacity is large enough that
/// nothing is evicted, so every committed unroll must survive to the end.
pub const CONFIG: &str = r#"
[layout]
width = 16
height = 16
[replay]
storage = "shm"
capacity_mib = 256
shard_count = 3
max_collectors = 16
subscriber_buffer = 16
status_interval_ms = 50
[collector]
episode_len_min = 3
episode_len_max = 160
send_timeout_ms = 500
"#;

pub struct Run {
    pub dir: tempfile::TempDir,
    pub config_path: std::path::PathBuf,
    pub config: Config,
}

impl Run {
    pub fn new() -> Self {
        Self::with_config(CONFIG)
    }

    /// A run whose processes all read config `text`.
    pub fn with_config(text: &str) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        // The run directory is the temp dir itself: owner-only, as sacnav makes the folders
        // it creates, whatever the umask the tests run under.
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o700))
            .expect("chmod run dir");
        let config_path = dir.path().join("test-config.toml");
        std::fs::write(&config_path, text).expect("write config");
        // The run's own files are owner-only; so is the config the test puts there.
        std::fs::set_permissions(&config_path, std::fs::Permissions::from_mode(0o600))
            .expect("chmod config");
        let config = Config::from_toml(text, "test").expect("config");
        Self {
            dir,
            config_path,
            config,
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn replay(&self) -> Proc {
        let mut cmd = Command::new(bin("sacnav-replay"));
        cmd.args(["run", "--dir"])
            .arg(self.path())
            .arg("--config")
            .arg(&self.config_path);
        Proc::spawn("replay", &mut cmd).expect("spawn replay")
    }

    pub fn collector(&self, id: u32, rate: u32) -> Proc {
        let mut cmd = Command::new(bin("sacnav-collector"));
        cmd.args(["--source", "synthetic", "--dir"])
            .arg(self.path())
            .arg("--config")
            .arg(&self.config_path)
            .args(["--id", &id.to_string(), "--rate", &rate.to_string()]);
        Proc::spawn("collector", &mut cmd).expect("spawn collector")
    }

    /// Runs `sacnav-replay verify`; returns whether it passed and its JSON report.
    pub fn verify(&self) -> (bool, serde_json::Value) {
        verify_dir(self.path())
    }

    pub fn frames(&self) -> u64 {
        read_status(self.path())
            .and_then(|s| s["frames"].as_u64())
            .unwrap_or(0)
    }
}

/// Runs `sacnav-replay verify` on run directory `dir`; returns whether it passed and its JSON
/// report.
pub fn verify_dir(dir: &Path) -> (bool, serde_json::Value) {
    let out = Command::new(bin("sacnav-replay"))
        .args(["verify", "--dir"])
        .arg(dir)
        .output()
        .expect("verify");
    let report = serde_json::from_slice(&out.stdout).expect("verify json");
    (out.status.success(), report)
}

/// Runs `sacnav-hostile --dir RUN_DIR --config CONFIG ARGS` to the end (within `timeout`),
/// asserts that it succeeded and returns its JSON report.
pub fn run_hostile(
    run_dir: &Path,
    config: &Path,
    args: &[&str],
    timeout: Duration,
) -> serde_json::Value {
    let mut cmd = Command::new(bin("sacnav-hostile"));
    cmd.arg("--dir")
        .arg(run_dir)
        .arg("--config")
        .arg(config)
        .args(args);
    let mut hostile = Proc::spawn("hostile", &mut cmd).expect("spawn hostile");
    let (status, out) = hostile.wait_timeout(timeout).expect("hostile finishes");
    assert!(status.success(), "hostile failed: {out}");
    serde_json::from_str(out.trim()).expect("hostile report")
}

/// Frames of collector `id` in committed unrolls of the run in `dir`.
pub fn committed_frames_of(dir: &Path, id: u32) -> u64 {
    committed_unrolls(dir)
        .map(|u| {
            u.iter()
                .filter(|u| u.collector_id == id)
                .map(|u| u64::from(u.len))
                .sum()
        })
        .unwrap_or(0)
}

/// Waits up to a minute until collector `id` has at least `frames` committed frames.
pub fn wait_committed(dir: &Path, id: u32, frames: u64, what: &str) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while committed_frames_of(dir, id) < frames {
        assert!(
            Instant::now() < deadline,
            "{what}: collector {id} has {} committed frames, not {frames}",
            committed_frames_of(dir, id)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// SIGKILLs every process a pid file of the run directory `dir` names: a launcher (or a
/// supervisor) that failed or was killed part way leaves its processes running (they are in
/// sessions of their own), and the pid files it keeps name them.
pub fn kill_pid_files(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(sacnav_shared::RunDir::new(dir).pids()) else {
        return;
    };
    for entry in entries.flatten() {
        if let Some(pid) = std::fs::read_to_string(entry.path())
            .ok()
            .and_then(|t| t.trim().parse::<i32>().ok())
            .filter(|&pid| pid > 0)
        {
            // SAFETY: kill(2) of a process the launcher under test started and named in its
            // run directory (it removes the files of the processes it stopped); one that has
            // exited meanwhile makes the call fail harmlessly.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}

/// Asserts that every unroll of `before` is still committed in the store of `run_dir`,
/// unchanged (`when`: the moment `before` was taken, for the message).
pub fn assert_still_stored(run_dir: &Path, before: &[UnrollSummary], when: &str) {
    let after: HashMap<u64, UnrollSummary> = committed_unrolls(run_dir)
        .expect("store")
        .into_iter()
        .map(|u| (u.seq, u))
        .collect();
    for u in before {
        assert_eq!(
            after.get(&u.seq),
            Some(u),
            "unroll {} committed {when} changed or vanished",
            u.seq
        );
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        kill_pid_files(self.path());
        let _ = Command::new(bin("sacnav-replay"))
            .args(["clean", "--dir"])
            .arg(self.path())
            .status();
    }
}
