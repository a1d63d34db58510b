//! `scripts/soak.sh`: the learning loop while its processes are SIGKILLed, then the checks.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use sacnav_shared::RunDir;
use sacnav_tests::{Proc, bin};

use crate::learner_run::LEARNER_CONFIG;

/// `scripts/soak.sh` with `args`, on the built binaries.
fn soak_command(args: &[&str]) -> Command {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/soak.sh");
    let bin_dir = bin("sacnav").parent().expect("bin dir").to_path_buf();
    let mut cmd = Command::new("bash");
    cmd.arg(&script).args(args).env("SACNAV_BIN", &bin_dir);
    cmd
}

/// A 150 s soak of a small run (the learner test's network, checkpoints every 2 updates):
/// collectors killed every 5 s, the replay at 20 s and every 40 s, the learner every 40 s
/// once it has checkpointed. Every check passes, the figures add up, and nothing is left.
#[test]
fn soak_sh_kills_on_schedule_and_every_check_passes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = dir.path().join("soak.toml");
    std::fs::write(&config, LEARNER_CONFIG).expect("config");
    let run = RunDir::new(dir.path().join("run"));
    let root = run.root().to_str().expect("utf-8 temp dir").to_string();
    let config_arg = config.to_str().expect("utf-8 temp dir").to_string();
    let mut cmd = soak_command(&[
        "--seconds",
        "150",
        "--dir",
        &root,
        "--config",
        &config_arg,
        "--collector-every",
        "5",
        "--replay-every",
        "40",
        "--learner-every",
        "40",
        "--seed",
        "1",
    ]);
    let mut proc = Proc::spawn("soak.sh", &mut cmd).expect("spawn soak.sh");
    let (status, out) = proc
        .wait_timeout(Duration::from_secs(330))
        .expect("soak.sh finishes");
    let log = std::fs::read_to_string(run.launch_log()).unwrap_or_default();
    assert!(status.success(), "soak.sh failed: {out}\n{log}");

    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.soak_json()).expect("soak.json"))
            .expect("soak.json is JSON");
    let printed: serde_json::Value = serde_json::from_str(out.trim()).expect("stdout is JSON");
    assert_eq!(printed, report, "stdout is the report");
    assert_eq!(report["passed"], true, "{report}");
    let checks = report["checks"].as_object().expect("checks");
    assert_eq!(checks.len(), 7, "{report}");
    assert!(checks.values().all(|ok| ok == true), "{report}");
    let n = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("{v} in {report}"));
    // The replay at 20, 60 and 100 s (none in the last 15 s); the learner when it has
    // checkpointed since its start, from 40 s; the collectors every 5 s.
    let kills = &report["kills"];
    assert_eq!(n(&kills["replay"]), 3, "{report}");
    assert!(n(&kills["learner"]) >= 1, "{report}");
    assert!(n(&kills["collector"]) >= 20, "{report}");
    assert!(n(&report["replay_restarts"]) >= 3, "{report}");
    let kills_total = n(&kills["replay"]) + n(&kills["learner"]) + n(&kills["collector"]);
    assert!(n(&report["restarts"]) >= kills_total, "{report}");
    // A resume after every learner kill, from what the killed one had checkpointed.
    let resumes = report["learner_resumes"].as_array().expect("resumes");
    assert!(resumes.len() as u64 >= n(&kills["learner"]), "{report}");
    assert!(resumes.iter().all(|r| n(r) > 0), "{report}");
    assert!(n(&report["learner_updates"]) > n(resumes.last().expect("a resume")));
    assert!(
        n(&report["frames"]) > 0 && n(&report["bad_frames"]) == 0,
        "{report}"
    );
    let judged = report["processes_judged"].as_array().expect("judged");
    assert!(
        judged.iter().any(|j| j["process"] == "collector-0"),
        "{report}"
    );
    // The launcher's status lines went to their own file, not into the report.
    let status = std::fs::read_to_string(run.process_out("launcher")).expect("launcher.out");
    assert!(status.lines().count() >= 100, "{status}");
    assert!(status.contains("restarts"), "{status}");
    // Nothing of the run left in /dev/shm: its shards and their link are gone.
    let canonical = std::fs::canonicalize(run.root()).expect("run dir");
    let shards = RunDir::shm_shards_for(&canonical);
    assert!(!shards.exists(), "{} outlived the soak", shards.display());
    assert!(
        run.shards().symlink_metadata().is_err(),
        "the shards link outlived the soak"
    );
}

/// A soak that cannot start says why with exit status 2, before it starts anything.
#[test]
fn soak_sh_refuses_a_bad_command_line_with_exit_status_2() {
    let dir = tempfile::tempdir().expect("temp dir");
    let busy = dir.path().join("busy");
    std::fs::create_dir_all(&busy).expect("dir");
    std::fs::write(busy.join("x"), "").expect("file");
    let busy = busy.to_str().expect("utf-8").to_string();
    for (args, says) in [
        (vec!["--seconds", "5", "--collectors", "1"], "--collectors"),
        (vec!["--dir", busy.as_str()], "--minutes"),
        (
            vec!["--seconds", "5", "--dir", busy.as_str()],
            "is not empty",
        ),
        (
            vec!["--seconds", "5", "--learner-every", "0"],
            "--learner-every",
        ),
    ] {
        let out = soak_command(&args).output().expect("soak.sh");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}
