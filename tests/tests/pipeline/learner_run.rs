//! A run directory for the learner tests, its replay started, and its checkpoints.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use sacnav_shared::CheckpointDir;
use sacnav_tests::{Proc, bin, wait_for_status};

/// A run for the learner: 16×16 images seen unpooled, small batches, frequent checkpoints.
pub const LEARNER_CONFIG: &str = r#"
[layout]
width = 16
height = 16
[replay]
capacity_mib = 64
shard_count = 1
status_interval_ms = 50
[sampler]
batch = 4
crop_len = 8
[learner]
image_scale = 1
min_stored_steps = 100
checkpoint_every = 2
keep_checkpoints = 2
metrics_every = 1
"#;

/// A sim collector's arguments for two environments, no camera, acting with the weights the
/// run publishes.
pub const LEARNED_COLLECTOR: [&str; 7] = [
    "--source",
    "sim",
    "--policy",
    "learned",
    "--no-camera",
    "--envs",
    "2",
];

/// The `policy_versions` of a collector's summary.
pub fn policy_versions(summary: &serde_json::Value) -> Vec<u64> {
    summary["policy_versions"]
        .as_array()
        .expect("policy_versions")
        .iter()
        .filter_map(serde_json::Value::as_u64)
        .collect()
}

/// Checks a learned collector's summary `out` (two environments) against the learner that
/// published its weights every second update: each environment acted with a published
/// version, and `learner`, stopped now, made at least that many updates.
pub fn assert_acted_with_published_weights(out: &str, learner: &mut Proc) {
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    let versions = policy_versions(&summary);
    assert_eq!(versions.len(), 2, "{summary}");
    assert!(
        versions.iter().all(|&v| v > 0 && v % 2 == 0),
        "every environment took published weights: {summary}"
    );
    let (status, out) = learner
        .stop(Duration::from_secs(60))
        .expect("learner stops");
    assert!(status.success(), "{out}");
    let learned: serde_json::Value = serde_json::from_str(out.trim()).expect("learner summary");
    assert!(
        learned["updates"].as_u64() >= versions.iter().max().copied(),
        "{learned}"
    );
}

/// Complete checkpoints (with their marker) under `root`, by update count.
pub fn complete_checkpoints(root: &Path) -> Vec<(u64, std::path::PathBuf)> {
    let mut found: Vec<(u64, std::path::PathBuf)> = std::fs::read_dir(root)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| CheckpointDir::new(p).is_complete())
                .filter_map(|p| {
                    let name = p.file_name()?.to_str()?.to_string();
                    Some((name.strip_prefix(CheckpointDir::PREFIX)?.parse().ok()?, p))
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

/// A temp dir with a learner config and a run directory, its replay started; every process
/// gets `--dir RUN --config FILE`. The shards are removed on drop.
pub struct LearnerRun {
    _dir: tempfile::TempDir,
    pub run_dir: std::path::PathBuf,
    pub config_path: std::path::PathBuf,
    replay: Option<Proc>,
}

impl LearnerRun {
    pub fn start(config: &str) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let config_path = dir.path().join("learner.toml");
        std::fs::write(&config_path, config).expect("config");
        let run_dir = dir.path().join("run");
        std::fs::create_dir_all(&run_dir).expect("run dir");
        let mut run = Self {
            _dir: dir,
            run_dir,
            config_path,
            replay: None,
        };
        run.replay = Some(run.spawn("sacnav-replay", &["run"]));
        wait_for_status(&run.run_dir, Duration::from_secs(20), |_| true).expect("replay status");
        run
    }

    /// Binary `name` with `args`, then the run's directory and config.
    pub fn command(&self, name: &str, args: &[&str]) -> Command {
        let mut cmd = Command::new(bin(name));
        cmd.args(args)
            .arg("--dir")
            .arg(&self.run_dir)
            .arg("--config")
            .arg(&self.config_path);
        cmd
    }

    /// Starts binary `name` with `args`, then the run's directory and config.
    pub fn spawn(&self, name: &str, args: &[&str]) -> Proc {
        Proc::spawn(name, &mut self.command(name, args)).expect("spawn")
    }
}

impl Drop for LearnerRun {
    fn drop(&mut self) {
        if let Some(mut r) = self.replay.take() {
            r.stop(Duration::from_secs(20));
        }
        let _ = Command::new(bin("sacnav-replay"))
            .args(["clean", "--dir"])
            .arg(&self.run_dir)
            .status();
    }
}
