//! The launcher: restarts killed collectors, stops in order, leaves nothing behind.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use sacnav_shared::{RunDir, RunIpc};
use sacnav_tests::{Proc, bin};

use crate::run::Run;

/// `scripts/launch.sh` with `args`, then the run's directory and config, on the built binaries.
fn launch_command(run: &Run, args: &[&str]) -> Command {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/launch.sh");
    let bin_dir = bin("sacnav-replay")
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let mut cmd = Command::new("bash");
    cmd.arg(&script)
        .args(args)
        .arg("--dir")
        .arg(run.path())
        .arg("--config")
        .arg(&run.config_path)
        .env("SACNAV_BIN", &bin_dir);
    cmd
}

/// No pid file and no shared memory of the run is left once the launcher has exited.
fn assert_nothing_left(run: &Run) {
    let pids_left: Vec<_> = std::fs::read_dir(RunDir::new(run.path()).pids())
        .expect("pids dir")
        .collect();
    assert!(pids_left.is_empty(), "pid files left: {pids_left:?}");
    let ipc = RunIpc::for_dir(run.path()).expect("run ipc");
    assert!(
        ipc.leftover_files().is_empty(),
        "stale shared memory: {:?}",
        ipc.leftover_files()
    );
}

#[test]
fn launcher_restarts_killed_collectors_and_leaves_nothing_behind() {
    let run = Run::new();
    let mut cmd = launch_command(
        &run,
        &[
            "--collectors",
            "3",
            "--seconds",
            "8",
            "--source",
            "synthetic",
            "--rate",
            "1500",
        ],
    );
    let mut launcher = Proc::spawn("launch.sh", &mut cmd).expect("spawn launch.sh");
    let mut seen_pids = Vec::new();
    let mut killed = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while killed < 3 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1200));
        let pid_file = RunDir::new(run.path())
            .pids()
            .join(format!("collector-{}.pid", killed % 3));
        let Some(pid) = std::fs::read_to_string(&pid_file)
            .ok()
            .and_then(|t| t.trim().parse::<i32>().ok())
        else {
            continue;
        };
        if seen_pids.contains(&pid) {
            continue;
        }
        seen_pids.push(pid);
        // SAFETY: kill(2) with a pid the launcher wrote for a process it started.
        unsafe { libc::kill(pid, libc::SIGKILL) };
        killed += 1;
    }
    assert_eq!(killed, 3, "could not find collectors to kill");
    let (status, out) = launcher
        .wait_timeout(Duration::from_secs(60))
        .expect("launch.sh exits");
    assert!(status.success(), "launch.sh failed: {out}");
    assert!(out.contains("frames/s"), "no status lines: {out}");
    let log = std::fs::read_to_string(RunDir::new(run.path()).launch_log()).expect("launch log");
    assert!(log.matches("restarting").count() >= 3, "{log}");

    let (ok, report) = run.verify();
    assert!(ok, "{report}");
    assert!(
        report["frames"].as_u64() > Some(1000) && report["bad_frames"] == 0,
        "{report}"
    );

    for pid in seen_pids {
        // SAFETY: signal 0 only checks whether the pid exists.
        let exists = unsafe { libc::kill(pid, 0) } == 0;
        assert!(!exists, "process {pid} outlived the launcher");
    }
    assert_nothing_left(&run);
}

/// A collector that cannot start (here: no Vulkan driver, as on a machine without Mesa's
/// software renderer) is not restarted for ever: after 5 quick deaths in a row the launcher
/// stops the run, shows the collector's error and exits non-zero, and the run, which stored
/// no frame, leaves nothing behind.
#[test]
fn launcher_stops_a_crash_looping_collector_and_shows_its_error() {
    let run = Run::new();
    let no_driver = run.path().join("no-such-icd.json");
    let mut cmd = launch_command(
        &run,
        &["--collectors", "1", "--seconds", "300", "--source", "sim"],
    );
    cmd.env("VK_ICD_FILENAMES", &no_driver)
        .env("VK_DRIVER_FILES", &no_driver);
    let mut launcher = Proc::spawn("launch.sh", &mut cmd).expect("spawn launch.sh");
    let (status, out) = launcher
        .wait_timeout(Duration::from_secs(90))
        .expect("the launcher gives up on its own");
    assert!(
        !status.success(),
        "a run that stored nothing succeeded: {out}"
    );
    let log = std::fs::read_to_string(RunDir::new(run.path()).launch_log()).expect("launch log");
    assert!(
        log.contains("collector 0 died 5 times in a row"),
        "no crash loop reported: {log}"
    );
    assert!(
        log.contains("no Vulkan adapter found"),
        "the collector's error is not shown: {log}"
    );
    assert!(log.contains("the run stored no frame"), "{log}");
    assert_nothing_left(&run);
}
