//! The launcher: restarts killed collectors and a killed replay, stops a crash loop, stops in
//! order, leaves nothing behind.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use sacnav_shared::{RunDir, RunIpc};
use sacnav_store::committed_unrolls;
use sacnav_tests::{Proc, bin, read_status, wait_for_status};

use crate::run::{Run, assert_still_stored, committed_frames_of, wait_committed};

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

/// `--external-collectors --collectors 0` runs only the replay: a collector started outside
/// the launch (as a Python `FramePublisher` would be) feeds it, SIGKILLed part way loses no
/// committed unroll, and the run ends cleanly with its frames stored and nothing left behind.
#[test]
fn launcher_with_external_collectors_runs_only_the_replay_for_them() {
    let run = Run::new();
    let mut cmd = launch_command(
        &run,
        &[
            "--external-collectors",
            "--collectors",
            "0",
            "--seconds",
            "6",
        ],
    );
    let mut launcher = Proc::spawn("launch.sh", &mut cmd).expect("spawn launch.sh");
    wait_for_status(run.path(), Duration::from_secs(60), |_| true).expect("replay came up");
    let mut outside = run.collector(40, 2000);
    wait_committed(run.path(), 40, 500, "external collector");
    outside.kill();
    let stored = committed_frames_of(run.path(), 40);
    let (status, out) = launcher
        .wait_timeout(Duration::from_secs(60))
        .expect("launch.sh exits");
    assert!(status.success(), "launch.sh failed: {out}");
    let log = std::fs::read_to_string(RunDir::new(run.path()).launch_log()).expect("launch log");
    assert!(log.contains("no collector of its own"), "{log}");
    let logs: Vec<String> = std::fs::read_dir(RunDir::new(run.path()).logs())
        .expect("logs")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .collect();
    assert!(
        !logs.iter().any(|name| name.starts_with("collector-")),
        "the launch started a collector: {logs:?}"
    );
    assert!(committed_frames_of(run.path(), 40) >= stored);
    let (ok, report) = run.verify();
    assert!(ok && report["bad_frames"] == 0, "{report}");
    assert_nothing_left(&run);
}

/// A collector that cannot start (here: no Vulkan driver, as on a machine without Mesa's
/// software renderer) is not restarted for ever: after 5 quick deaths in a row the launcher
/// stops the run, shows the collector's error and exits non-zero, and the run, which stored
/// no frame, leaves nothing behind. The replay of such a run once ignored SIGTERM (it slept on
/// a wake-up that never came); it must stop on it.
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
    // The replay, whose collectors kept dying, still stops on SIGTERM at once.
    assert!(!log.contains("ignored SIGTERM"), "{log}");
    assert_nothing_left(&run);
}

/// The learning loop under the launcher, for the replay-restart test: learned collectors
/// rendering 16 × 16 views, a learner that starts after 100 stored steps and publishes every
/// second update, and room for every frame (nothing is evicted, so every committed unroll must
/// still be there at the end).
const RESTART_CONFIG: &str = r#"
[layout]
width = 16
height = 16
[replay]
capacity_mib = 256
shard_count = 2
status_interval_ms = 50
[collector]
send_timeout_ms = 500
[sampler]
batch = 4
crop_len = 8
[learner]
image_scale = 1
min_stored_steps = 100
checkpoint_every = 100
keep_checkpoints = 2
metrics_every = 1
publish_every = 2
"#;

/// The pid in `name`'s pid file, if it is there.
fn pid_of(run: &Run, name: &str) -> Option<i32> {
    std::fs::read_to_string(RunDir::new(run.path()).pid_file(name))
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// Update counts of the learner's metrics lines, in file order.
fn learner_updates(run: &Run) -> Vec<u64> {
    std::fs::read_to_string(RunDir::new(run.path()).metrics_file())
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()?["updates"].as_u64())
        .collect()
}

/// SIGKILL of the replay in the middle of the learning loop, twice: the launcher restarts it,
/// it recovers every unroll committed before the kill (unchanged), the collector (never
/// restarted) re-attaches and its new frames are stored, the learner (never restarted) trains
/// on, the collector still acts with the learner's weights at the end, and every frame
/// verifies.
#[test]
fn launcher_restarts_a_killed_replay_and_the_learning_loop_goes_on() {
    let run = Run::with_config(RESTART_CONFIG);
    let mut cmd = launch_command(
        &run,
        &[
            "--collectors",
            "1",
            "--envs",
            "2",
            "--source",
            "sim",
            "--learner",
        ],
    );
    let mut launcher = Proc::spawn("launch.sh", &mut cmd).expect("spawn launch.sh");
    let deadline = Instant::now() + Duration::from_secs(180);
    while learner_updates(&run).len() < 3 {
        assert!(Instant::now() < deadline, "the learner never trained");
        assert!(launcher.is_running(), "the launcher exited");
        std::thread::sleep(Duration::from_millis(100));
    }
    let learner_pid = pid_of(&run, "learner").expect("learner pid");
    let collector_pid = pid_of(&run, "collector-0").expect("collector pid");
    let updates_at_first_kill = learner_updates(&run).last().copied().unwrap_or(0);

    for kill in 1..=2 {
        let replay = pid_of(&run, "replay").expect("replay pid");
        // Unrolls are committed at episode ends and every 100 steps: wait for a few of this
        // replay's own.
        wait_for_status(run.path(), Duration::from_secs(90), |s| {
            s["pid"].as_i64() == Some(i64::from(replay)) && s["unrolls"].as_u64() >= Some(6)
        })
        .unwrap_or_else(|| panic!("the replay committed too few unrolls before kill {kill}"));
        // SAFETY: kill(2) with a pid the launcher wrote for a process it started.
        unsafe { libc::kill(replay, libc::SIGKILL) };
        let snapshot = committed_unrolls(run.path()).expect("store readable without a replay");
        assert!(
            snapshot.len() >= 6,
            "only {} unrolls before kill {kill}",
            snapshot.len()
        );

        let restarted = wait_for_status(run.path(), Duration::from_secs(30), |s| {
            s["pid"].as_i64() != Some(i64::from(replay))
                && s["recovered_unrolls"].as_u64() >= Some(snapshot.len() as u64)
                && s["frames"].as_u64() > Some(100)
        })
        .unwrap_or_else(|| panic!("no restarted replay took new frames after kill {kill}"));
        assert_eq!(restarted["discarded_on_recovery"], 0, "{restarted}");
        assert_still_stored(run.path(), &snapshot, &format!("before kill {kill}"));
    }
    let deadline = Instant::now() + Duration::from_secs(60);
    while learner_updates(&run).last().copied().unwrap_or(0) < updates_at_first_kill + 10 {
        assert!(Instant::now() < deadline, "the learner stopped training");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(
        pid_of(&run, "learner"),
        Some(learner_pid),
        "the learner was restarted"
    );
    assert_eq!(
        pid_of(&run, "collector-0"),
        Some(collector_pid),
        "the collector was restarted"
    );

    let (status, out) = launcher
        .stop(Duration::from_secs(120))
        .expect("the launcher stops on SIGTERM");
    assert!(status.success(), "launch.sh failed: {out}");
    let log = std::fs::read_to_string(RunDir::new(run.path()).launch_log()).expect("launch log");
    assert_eq!(log.matches("the replay (pid").count(), 2, "{log}");
    assert!(!log.contains("ignored SIGTERM"), "{log}");
    let updates = learner_updates(&run);
    assert!(
        updates.windows(2).all(|w| w[0] < w[1]),
        "the learner's update count went back: {updates:?}"
    );
    let collector_log = std::fs::read_to_string(RunDir::new(run.path()).process_log("collector-0"))
        .expect("collector log");
    let summary: serde_json::Value = collector_log
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| panic!("no collector summary: {collector_log}"));
    let versions = crate::learner_run::policy_versions(&summary);
    assert!(
        versions.len() == 2 && versions.iter().all(|&v| v > 0 && v % 2 == 0),
        "the collector lost the learner's weights: {summary}"
    );

    let (ok, report) = run.verify();
    assert!(ok, "{report}");
    assert_eq!(report["bad_frames"], 0, "{report}");
    let status = read_status(run.path()).expect("final status");
    assert_eq!(status["evicted_unrolls"], 0, "{status}");
    assert_nothing_left(&run);
    // Logs, pid files, metrics, checkpoints, status files and shards: the owner's alone.
    crate::permissions::assert_owner_only(run.path());
}

#[test]
fn launcher_runs_the_bridge_on_both_sides_and_restarts_a_killed_export() {
    // Mutual TLS, as a new user sets it up: the run's certificates from `sacnav-bridge
    // certs`, each machine's config naming the authority and its own pair.
    let certs = tempfile::tempdir().expect("certs dir");
    crate::bridge::make_certs(certs.path(), &["machine-a", "machine-b"]);
    let with_certs = |name: &str| crate::bridge::tls_config(crate::run::CONFIG, certs.path(), name);
    let replay_side = Run::with_config(&with_certs("import"));
    let collector_side = Run::with_config(&with_certs("machine-a"));
    let endpoint = format!(
        "tls/127.0.0.1:{}",
        sacnav_tests::free_tcp_port().expect("port")
    );
    let name = format!("launch-{}", std::process::id());
    let bridge_args = |flag: &'static str| [flag, endpoint.as_str(), "--run", name.as_str()];
    // Both run until stopped (SIGTERM, as Ctrl-C would).
    let mut args = vec!["--collectors", "1", "--rate", "300"];
    args.extend(bridge_args("--listen"));
    let mut here = Proc::spawn("launch.sh", &mut launch_command(&replay_side, &args))
        .expect("spawn launch.sh");
    wait_for_status(replay_side.path(), Duration::from_secs(20), |_| true).expect("replay");
    let mut args = vec!["--collectors", "2", "--rate", "300", "--first-id", "500"];
    args.extend(bridge_args("--remote-collectors"));
    let mut there = Proc::spawn("launch.sh", &mut launch_command(&collector_side, &args))
        .expect("spawn launch.sh");
    wait_committed(
        replay_side.path(),
        500,
        300,
        "frames from the collector machine",
    );

    // A second collector machine whose ids overlap the first's is refused, and says so.
    let third = Run::with_config(&with_certs("machine-b"));
    let mut args = vec!["--collectors", "1", "--seconds", "30", "--first-id", "501"];
    args.extend(bridge_args("--remote-collectors"));
    let out = launch_command(&third, &args)
        .output()
        .expect("third launcher");
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("refused") && text.contains("overlap"),
        "{text}"
    );

    // The export SIGKILLed mid-run is restarted, and frames flow again.
    let pid_file = RunDir::new(collector_side.path()).pid_file("bridge");
    let pid: i32 = std::fs::read_to_string(&pid_file)
        .expect("bridge pid file")
        .trim()
        .parse()
        .expect("pid");
    // SAFETY: kill(2) of the export the launcher under test started.
    unsafe { libc::kill(pid, libc::SIGKILL) };
    let before = committed_frames_of(replay_side.path(), 500);
    wait_committed(
        replay_side.path(),
        500,
        before + 300,
        "after the export's SIGKILL",
    );
    let log = std::fs::read_to_string(RunDir::new(collector_side.path()).launch_log())
        .expect("launch log");
    assert!(log.contains("the bridge (pid"), "{log}");
    for launcher in [&mut there, &mut here] {
        let (status, out) = launcher
            .stop(Duration::from_secs(60))
            .expect("launcher stops on SIGTERM");
        assert!(status.success(), "{out}");
    }

    let unrolls = committed_unrolls(replay_side.path()).expect("store");
    for id in [0, 500, 501] {
        assert!(
            unrolls.iter().any(|u| u.collector_id == id),
            "no unroll of collector {id}"
        );
    }
    let (ok, report) = replay_side.verify();
    assert!(ok, "verify failed: {report}");
    assert_eq!(report["bad_frames"], 0);
    assert_nothing_left(&replay_side);
    assert_nothing_left(&collector_side);
}

/// A bad command line stops before anything starts, with exit status 2 and the option named;
/// `--help` explains the restart rules.
#[test]
fn launcher_refuses_a_bad_command_line_with_exit_status_2() {
    let run = Run::new();
    for (args, says) in [
        (&["--envs", "4"][..], "--envs 4 needs --source sim"),
        (
            &["--collectors", "0"][..],
            "0 needs --listen or --external-collectors",
        ),
        (
            &["--source", "sim", "--policy", "learned"][..],
            "needs --learner",
        ),
        (&["--collectors", "many"][..], "invalid value 'many'"),
    ] {
        let out = launch_command(&run, args).output().expect("launch.sh");
        let text = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {text}");
        assert!(text.contains(says), "{args:?}: {text}");
    }
    assert!(
        !RunDir::new(run.path()).launch_log().exists(),
        "a refused launch started a run"
    );
    let out = launch_command(&run, &["--help"])
        .output()
        .expect("launch.sh");
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{help}");
    assert!(
        help.contains("5 times in a row") && help.contains("--remote-collectors"),
        "{help}"
    );
}
