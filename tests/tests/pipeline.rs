//! Process-level tests of the pipeline: real replay and collector processes in a temp dir
//! each, killed with SIGKILL at random moments.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use sacnav_collector::{SyntheticFrames, episode_len};
use sacnav_replay::{CropBatch, CropSampler, SampleError, committed_unrolls};
use sacnav_shared::{Config, FrameHeader, RunIpc, SplitMix64};
use sacnav_tests::{Proc, bin, read_status, wait_for_status};

/// A small layout keeps the test's memory and CPU modest; capacity is large enough that
/// nothing is evicted, so every committed unroll must survive to the end.
const CONFIG: &str = r#"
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

struct Run {
    dir: tempfile::TempDir,
    config_path: std::path::PathBuf,
    config: Config,
}

impl Run {
    fn new() -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let config_path = dir.path().join("test-config.toml");
        std::fs::write(&config_path, CONFIG).expect("write config");
        let config = Config::from_toml(CONFIG, "test").expect("config");
        Self {
            dir,
            config_path,
            config,
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn replay(&self) -> Proc {
        let mut cmd = Command::new(bin("sacnav-replay"));
        cmd.args(["run", "--dir"])
            .arg(self.path())
            .arg("--config")
            .arg(&self.config_path);
        Proc::spawn("replay", &mut cmd).expect("spawn replay")
    }

    fn collector(&self, id: u32, rate: u32) -> Proc {
        let mut cmd = Command::new(bin("sacnav-collector"));
        cmd.args(["--source", "synthetic", "--dir"])
            .arg(self.path())
            .arg("--config")
            .arg(&self.config_path)
            .args(["--id", &id.to_string(), "--rate", &rate.to_string()]);
        Proc::spawn("collector", &mut cmd).expect("spawn collector")
    }

    /// Runs `sacnav-replay verify`; returns whether it passed and its JSON report.
    fn verify(&self) -> (bool, serde_json::Value) {
        let out = Command::new(bin("sacnav-replay"))
            .args(["verify", "--dir"])
            .arg(self.path())
            .output()
            .expect("verify");
        let report = serde_json::from_slice(&out.stdout).expect("verify json");
        (out.status.success(), report)
    }

    fn frames(&self) -> u64 {
        read_status(self.path())
            .and_then(|s| s["frames"].as_u64())
            .unwrap_or(0)
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = Command::new(bin("sacnav-replay"))
            .args(["clean", "--dir"])
            .arg(self.path())
            .status();
    }
}

/// Reads crops continuously from another process's store and checks every valid step against
/// the synthetic frame it must be, byte for byte. Returns (crops checked, torn crops).
fn checking_sampler(
    dir: std::path::PathBuf,
    config: Config,
    stop: Arc<AtomicBool>,
    checked: Arc<AtomicU64>,
) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let layout = config.layout.clone();
        let (min, max) = (
            config.collector.episode_len_min,
            config.collector.episode_len_max,
        );
        let mut torn = 0;
        let synth = SyntheticFrames::new(&layout);
        let mut sampler = None;
        let mut batch = CropBatch::new(&layout, 8, 20);
        let mut expect_body = vec![0u64; layout.body_bytes() / 8];
        while !stop.load(Ordering::Relaxed) {
            let Some(s) = sampler.as_mut() else {
                sampler = CropSampler::open(&dir, Some(&layout), 11).ok();
                std::thread::sleep(Duration::from_millis(20));
                continue;
            };
            match s.sample(&mut batch) {
                Ok(()) => {}
                Err(SampleError::Empty) => {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                }
                Err(e) => panic!("sampling failed: {e}"),
            }
            for b in 0..batch.batch() {
                let info = batch.crops[b];
                for t in 0..batch.crop_len() {
                    let i = b * batch.crop_len() + t;
                    let valid = (t as u32) < info.len;
                    assert_eq!(
                        batch.valid[i] == 1,
                        valid,
                        "validity mask of crop {info:?} step {t}"
                    );
                    if !valid {
                        assert!(
                            batch.headers[i] == FrameHeader::default(),
                            "padding not zeroed"
                        );
                        continue;
                    }
                    let h = batch.headers[i];
                    let step = info.first_step + t as u32;
                    let len = episode_len(info.collector_id, info.episode_id, min, max);
                    let mut want = FrameHeader::default();
                    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut expect_body);
                    synth.write(
                        info.collector_id,
                        info.episode_id,
                        step,
                        len,
                        &mut want,
                        body,
                    );
                    if h != want || batch.body_of(&layout, b, t) != *body {
                        torn += 1;
                    }
                }
                checked.fetch_add(1, Ordering::Relaxed);
            }
        }
        torn
    })
}

#[test]
fn pipeline_survives_sigkill_of_collectors_and_replay() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    let rate = 600;
    let mut collectors: Vec<Proc> = (0..3).map(|id| run.collector(id, rate)).collect();
    wait_for_status(run.path(), Duration::from_secs(20), |s| {
        s["frames"].as_u64() > Some(500)
    })
    .expect("frames flow");

    let stop = Arc::new(AtomicBool::new(false));
    let checked = Arc::new(AtomicU64::new(0));
    let sampler = checking_sampler(
        run.path().to_path_buf(),
        run.config.clone(),
        Arc::clone(&stop),
        Arc::clone(&checked),
    );

    let mut rng = SplitMix64::new(0x5EED);
    let mut kills = 0;
    let mut snapshot_checked = false;
    let mut before_replay_kill = Vec::new();
    for round in 0..12 {
        // Kill a random collector at a random moment, restart it, and check that the replay kept
        // storing frames from the survivors while it was gone.
        std::thread::sleep(Duration::from_millis(100 + rng.below(400)));
        let victim = rng.below(3) as usize;
        collectors[victim].signal(libc::SIGKILL);
        let dead = collectors[victim]
            .wait_timeout(Duration::from_secs(5))
            .expect("killed collector exits");
        assert!(!dead.0.success());
        kills += 1;
        let before = run.frames();
        wait_for_status(run.path(), Duration::from_secs(10), |s| {
            s["frames"].as_u64() > Some(before + 100)
        })
        .unwrap_or_else(|| panic!("replay stopped ingesting from survivors after kill {kills}"));
        collectors[victim] = run.collector(victim as u32, rate);

        if round == 5 {
            // SIGKILL the replay; everything committed so far must come back on restart.
            replay.signal(libc::SIGKILL);
            replay
                .wait_timeout(Duration::from_secs(5))
                .expect("killed replay exits");
            let snapshot =
                committed_unrolls(run.path()).expect("store readable while replay is dead");
            assert!(
                snapshot.len() > 20,
                "only {} unrolls committed before the replay kill",
                snapshot.len()
            );
            assert!(snapshot.iter().all(|u| u.bad_frames == 0));
            std::fs::remove_file(run.path().join("replay-status.json")).expect("remove old status");
            replay = run.replay();
            let status = wait_for_status(run.path(), Duration::from_secs(20), |_| true)
                .expect("restarted replay status");
            assert_eq!(
                status["recovered_unrolls"].as_u64(),
                Some(snapshot.len() as u64),
                "{status}"
            );
            assert_eq!(
                status["discarded_on_recovery"].as_u64(),
                Some(0),
                "{status}"
            );
            wait_for_status(run.path(), Duration::from_secs(20), |s| {
                s["frames"].as_u64() > Some(300)
            })
            .expect("collectors reconnect to the restarted replay");
            let after: HashMap<u64, _> = committed_unrolls(run.path())
                .expect("store")
                .into_iter()
                .map(|u| (u.seq, u))
                .collect();
            for u in &snapshot {
                assert_eq!(
                    after.get(&u.seq),
                    Some(u),
                    "unroll committed before the replay kill changed or vanished"
                );
            }
            snapshot_checked = true;
            before_replay_kill = snapshot;
        }
    }
    assert!(kills >= 10 && snapshot_checked);

    // A hostile publisher: every garbage frame counted, none stored.
    let invalid_before = read_status(run.path())
        .and_then(|s| s["invalid"].as_u64())
        .unwrap_or(0);
    assert_eq!(
        invalid_before, 0,
        "valid collectors produced invalid frames"
    );
    let mut hostile_cmd = Command::new(bin("sacnav-hostile"));
    hostile_cmd
        .arg("--dir")
        .arg(run.path())
        .arg("--config")
        .arg(&run.config_path)
        .args(["--id", "99", "--count", "70"]);
    let mut hostile = Proc::spawn("hostile", &mut hostile_cmd).expect("spawn hostile");
    let (status, out) = hostile
        .wait_timeout(Duration::from_secs(30))
        .expect("hostile finishes");
    assert!(status.success(), "hostile failed: {out}");
    let report: serde_json::Value = serde_json::from_str(out.trim()).expect("hostile report");
    assert_eq!(report["sent"], 70);
    let s = wait_for_status(run.path(), Duration::from_secs(10), |s| {
        s["invalid"].as_u64() >= Some(70)
    })
    .expect("garbage counted");
    std::thread::sleep(Duration::from_millis(300));
    let s = read_status(run.path()).unwrap_or(s);
    assert_eq!(s["invalid"].as_u64(), Some(70), "{s}");
    for kind in [
        "magic",
        "checksum",
        "layout",
        "collector_id",
        "goal_class",
        "non_finite",
    ] {
        assert!(
            s["invalid_by_reason"][kind].as_u64() > Some(0),
            "no {kind} frames counted: {s}"
        );
    }

    std::thread::sleep(Duration::from_millis(300));
    stop.store(true, Ordering::Relaxed);
    let torn = sampler.join().expect("sampler thread");
    let crops = checked.load(Ordering::Relaxed);
    assert_eq!(torn, 0, "the sampler returned torn frames");
    assert!(crops > 200, "only {crops} crops checked");

    for c in &mut collectors {
        let (status, _) = c
            .stop(Duration::from_secs(10))
            .expect("collector stops on SIGTERM");
        assert!(status.success());
    }
    let (status, _) = replay
        .stop(Duration::from_secs(10))
        .expect("replay stops on SIGTERM");
    assert!(status.success());

    let unrolls = committed_unrolls(run.path()).expect("store");
    // Nothing is evicted at this capacity: every unroll committed before any of the kills is
    // still there, unchanged, at the end.
    let at_end: HashMap<u64, _> = unrolls.iter().map(|u| (u.seq, u)).collect();
    assert!(
        before_replay_kill
            .iter()
            .all(|u| at_end.get(&u.seq) == Some(&u))
    );
    assert_eq!(
        read_status(run.path()).and_then(|s| s["evicted_unrolls"].as_u64()),
        Some(0)
    );
    assert!(
        unrolls.iter().all(|u| u.collector_id < 3),
        "a hostile frame was stored"
    );
    let (ok, report) = run.verify();
    assert!(ok, "verify failed: {report}");
    assert_eq!(report["bad_frames"], 0);
    assert_eq!(report["unrolls"].as_u64(), Some(unrolls.len() as u64));

    // Killed processes' shared memory was reclaimed by dead-node cleanup; what remains is only
    // iceoryx2's persistent per-run node counter, which `clean` removes.
    let ipc = RunIpc::for_dir(run.path()).expect("run ipc");
    let left: Vec<_> = ipc
        .leftover_files()
        .into_iter()
        .filter(|p| !p.to_string_lossy().ends_with(".global_mgmt"))
        .collect();
    assert!(left.is_empty(), "stale iceoryx2 files: {left:?}");
    let clean = Command::new(bin("sacnav-replay"))
        .args(["clean", "--keep-shards", "--dir"])
        .arg(run.path())
        .status()
        .expect("clean");
    assert!(clean.success());
    assert!(
        ipc.leftover_files().is_empty(),
        "{:?}",
        ipc.leftover_files()
    );
}

#[test]
fn launcher_restarts_killed_collectors_and_leaves_nothing_behind() {
    let run = Run::new();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/launch.sh");
    let bin_dir = bin("sacnav-replay")
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let mut cmd = Command::new("bash");
    cmd.arg(&script)
        .args([
            "--collectors",
            "3",
            "--seconds",
            "8",
            "--source",
            "synthetic",
            "--rate",
            "1500",
            "--dir",
        ])
        .arg(run.path())
        .arg("--config")
        .arg(&run.config_path)
        .env("SACNAV_BIN", &bin_dir);
    let mut launcher = Proc::spawn("launch.sh", &mut cmd).expect("spawn launch.sh");
    let mut seen_pids = Vec::new();
    let mut killed = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while killed < 3 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1200));
        let pid_file = run
            .path()
            .join("pids")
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
    let log =
        std::fs::read_to_string(run.path().join("logs").join("launch.log")).expect("launch log");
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
    let pids_left: Vec<_> = std::fs::read_dir(run.path().join("pids"))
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
fn mismatched_layouts_and_bad_configs_are_refused_with_both_sides_named() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    let other = run.path().join("other.toml");
    std::fs::write(&other, "[layout]\nwidth = 32\nheight = 32\n").expect("write");
    let out = Command::new(bin("sacnav-collector"))
        .arg("--dir")
        .arg(run.path())
        .arg("--config")
        .arg(&other)
        .args(["--frames", "10"])
        .output()
        .expect("collector");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("16x16") && err.contains("32x32"), "{err}");
    replay.stop(Duration::from_secs(10)).expect("replay stops");

    let bad = run.path().join("bad.toml");
    std::fs::write(&bad, "[replay]\nmax_unroll = 1000\n").expect("write");
    let out = Command::new(bin("sacnav-replay"))
        .args(["run", "--dir"])
        .arg(run.path())
        .arg("--config")
        .arg(&bad)
        .output()
        .expect("replay");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("replay.max_unroll = 1000"), "{err}");
    let out = Command::new(bin("sacnav-replay"))
        .args(["verify", "--dir"])
        .arg(run.path().join("nowhere"))
        .output()
        .expect("verify");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nowhere"));
}

#[test]
fn shm_shards_of_a_deleted_run_directory_are_found_and_removed() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    replay.stop(Duration::from_secs(10)).expect("replay stops");
    let target = std::fs::read_link(run.path().join("shards")).expect("shards symlink");
    assert!(target.starts_with("/dev/shm") && target.join("index.snv").is_file());
    // The run directory disappears without `clean`: its shards are orphans now.
    let ipc = RunIpc::for_dir(run.path()).expect("run ipc");
    std::fs::remove_dir_all(run.path()).expect("remove run dir");
    let out = Command::new(bin("sacnav-replay"))
        .args(["clean", "--orphans"])
        .output()
        .expect("clean --orphans");
    assert!(out.status.success());
    assert!(
        !target.exists(),
        "orphaned shards survived: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        ipc.leftover_files().is_empty(),
        "{:?}",
        ipc.leftover_files()
    );
}

#[test]
fn simulated_collectors_fill_the_replay_with_valid_episodes() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    // One collector with one environment (id 0), one stepping three (ids 1, 2, 3) and
    // rendering their views together.
    let mut collectors: Vec<Proc> = [("random", 0, 1, 1500), ("roomba", 1, 3, 500)]
        .iter()
        .map(|&(policy, id, envs, steps)| {
            let mut cmd = Command::new(bin("sacnav-collector"));
            cmd.args(["--source", "sim", "--policy", policy, "--dir"])
                .arg(run.path())
                .arg("--config")
                .arg(&run.config_path)
                .args(["--id", &id.to_string(), "--envs", &envs.to_string()])
                .args(["--frames", &steps.to_string()]);
            Proc::spawn("sim collector", &mut cmd).expect("spawn")
        })
        .collect();
    for c in &mut collectors {
        let (status, out) = c
            .wait_timeout(Duration::from_secs(120))
            .expect("collector finishes");
        assert!(status.success(), "{out}");
    }
    let s = wait_for_status(run.path(), Duration::from_secs(20), |s| {
        s["frames"].as_u64() >= Some(3000)
    })
    .expect("all frames stored");
    assert_eq!(s["invalid"], 0, "{s}");
    // 3000 steps of 100-step episodes (fewer when one succeeds): the replay reports the
    // recent episodes' return and success rate.
    assert!(s["episodes"].as_u64() >= Some(24), "{s}");
    let ret = s["recent_mean_return"].as_f64().expect("mean return");
    let sr = s["recent_success_rate"].as_f64().expect("success rate");
    assert!(
        ret.is_finite() && ret != 0.0 && (0.0..=1.0).contains(&sr),
        "{s}"
    );
    replay.stop(Duration::from_secs(10)).expect("replay stops");
    let (ok, report) = run.verify();
    assert!(ok && report["frames"].as_u64() >= Some(2900), "{report}");
    // Crops carry real LiDAR scans and the goal of their episode.
    let mut sampler = CropSampler::open(run.path(), Some(&run.config.layout), 3).expect("sampler");
    let mut batch = CropBatch::new(&run.config.layout, 16, 20);
    let mut ids = std::collections::BTreeSet::new();
    for _ in 0..12 {
        sampler.sample(&mut batch).expect("sample");
        for (i, h) in batch.headers.iter().enumerate() {
            if batch.valid[i] == 1 {
                ids.insert(h.collector_id);
            }
        }
    }
    assert_eq!(
        ids.into_iter().collect::<Vec<_>>(),
        [0, 1, 2, 3],
        "every environment's frames are stored under its own collector id"
    );
    for (i, h) in batch.headers.iter().enumerate() {
        if batch.valid[i] == 1 {
            assert!(h.goal_class < 9 && h.geodesic.is_finite() && h.geodesic >= 0.0);
            let scan = &batch.lidar[i * 666..(i + 1) * 666];
            assert!(scan.iter().any(|&v| v != 0.0), "empty LiDAR scan");
            let rgb = &batch.rgb[i * 768..(i + 1) * 768];
            assert!(rgb.iter().any(|&v| v != 0), "the camera image is empty");
            let depth = &batch.depth[i * 256..(i + 1) * 256];
            assert!(
                depth.iter().all(|&d| d.is_finite() && d >= 0.0) && depth.iter().any(|&d| d > 0.0)
            );
        }
    }
}

/// A run for the learner: 16×16 images seen unpooled, small batches, frequent checkpoints.
const LEARNER_CONFIG: &str = r#"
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

/// Complete checkpoints (with their marker) under `root`, by update count.
fn complete_checkpoints(root: &Path) -> Vec<(u64, std::path::PathBuf)> {
    let mut found: Vec<(u64, std::path::PathBuf)> = std::fs::read_dir(root)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.join("COMPLETE").is_file())
                .filter_map(|p| {
                    let name = p.file_name()?.to_str()?.to_string();
                    Some((name.strip_prefix("ckpt-")?.parse().ok()?, p))
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

/// A temp dir with a learner config and a run directory, its replay started; every process
/// gets `--dir RUN --config FILE`. The shards are removed on drop.
struct LearnerRun {
    _dir: tempfile::TempDir,
    run_dir: std::path::PathBuf,
    config_path: std::path::PathBuf,
    replay: Option<Proc>,
}

impl LearnerRun {
    fn start(config: &str) -> Self {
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

    /// Starts binary `name` with `args`, then the run's directory and config.
    fn spawn(&self, name: &str, args: &[&str]) -> Proc {
        let mut cmd = Command::new(bin(name));
        cmd.args(args)
            .arg("--dir")
            .arg(&self.run_dir)
            .arg("--config")
            .arg(&self.config_path);
        Proc::spawn(name, &mut cmd).expect("spawn")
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

#[test]
fn a_learner_killed_mid_run_resumes_from_its_newest_complete_checkpoint() {
    let run = LearnerRun::start(LEARNER_CONFIG);
    let run_dir = run.run_dir.clone();
    let mut collector = run.spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--rate", "400"],
    );
    let learner = |extra: &[&str]| {
        let mut args = vec!["run"];
        args.extend_from_slice(extra);
        run.spawn("sacnav-learner", &args)
    };
    let checkpoints = run_dir.join("learner").join("checkpoints");

    // Let it write a few checkpoints, then SIGKILL it at an arbitrary moment.
    let mut first = learner(&[]);
    let deadline = Instant::now() + Duration::from_secs(120);
    while complete_checkpoints(&checkpoints).last().map_or(0, |c| c.0) < 6 {
        assert!(Instant::now() < deadline, "no checkpoints appeared");
        assert!(first.is_running(), "the learner exited early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut rng = SplitMix64::new(std::process::id().into());
    std::thread::sleep(Duration::from_millis(rng.below(400)));
    first.signal(libc::SIGKILL);
    let _ = first.wait_timeout(Duration::from_secs(10));
    let kept = complete_checkpoints(&checkpoints);
    // keep_checkpoints = 2, plus one when the kill fell between a rename and the pruning.
    assert!(!kept.is_empty() && kept.len() <= 3, "{kept:?}");
    let (newest, newest_path) = kept.last().cloned().expect("a checkpoint");

    // Half-written checkpoints (no marker, or a temporary name) must never be loaded.
    let fake = checkpoints.join("ckpt-999999999999");
    std::fs::create_dir_all(&fake).expect("fake");
    std::fs::write(fake.join("critic.bpk"), b"half written").expect("fake file");
    let tmp = checkpoints.join(".tmp-ckpt-999999999998");
    std::fs::create_dir_all(&tmp).expect("tmp");
    std::fs::write(tmp.join("COMPLETE"), b"x").expect("tmp marker");

    let target = newest + 4;
    let mut second = learner(&["--resume", "--updates", &target.to_string()]);
    let (status, out) = second
        .wait_timeout(Duration::from_secs(120))
        .expect("resumed learner finishes");
    assert!(status.success(), "{out}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(summary["updates"].as_u64(), Some(target), "{summary}");
    assert_eq!(
        summary["resumed_from"].as_str(),
        newest_path.to_str(),
        "resumed from the newest complete checkpoint"
    );
    // Every metrics line is whole JSON, and training went on past the checkpoint.
    let metrics = std::fs::read_to_string(run_dir.join("learner/metrics.jsonl")).expect("metrics");
    let lines: Vec<serde_json::Value> = metrics
        .lines()
        .map(|l| serde_json::from_str(l).expect("a whole JSON line"))
        .collect();
    assert!(lines.iter().any(|l| l["updates"].as_u64() == Some(target)));
    assert!(
        lines
            .iter()
            .all(|l| l["critic_loss"].as_f64().is_some_and(f64::is_finite))
    );
    assert!(
        !fake.exists() && !tmp.exists(),
        "half-written checkpoints are removed"
    );
    let after = complete_checkpoints(&checkpoints);
    assert!(
        after.len() <= 2,
        "old checkpoints are pruned again: {after:?}"
    );
    assert_eq!(after.last().map(|c| c.0), Some(target), "{after:?}");
    collector.stop(Duration::from_secs(10));
}

#[test]
fn collectors_act_with_the_weights_the_learner_publishes() {
    let run = LearnerRun::start(&format!("{LEARNER_CONFIG}publish_every = 2\n"));
    let mut learner = run.spawn("sacnav-learner", &["run"]);
    // Synthetic frames get the learner going; wait for its first updates (and weights).
    let mut warmup = run.spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--id", "10", "--frames", "400"],
    );
    let (status, out) = warmup
        .wait_timeout(Duration::from_secs(60))
        .expect("warm-up collector finishes");
    assert!(status.success(), "{out}");
    let metrics = run.run_dir.join("learner").join("metrics.jsonl");
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::read_to_string(&metrics).map_or(0, |m| m.lines().count()) < 2 {
        assert!(Instant::now() < deadline, "the learner never trained");
        assert!(learner.is_running(), "the learner exited");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Two environments acting with the learned policy: random until the first weights come,
    // then the newest weights at every episode start.
    let mut collector = run.spawn(
        "sacnav-collector",
        &[
            "--source",
            "sim",
            "--policy",
            "learned",
            "--no-camera",
            "--envs",
            "2",
            "--frames",
            "1500",
        ],
    );
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(240))
        .expect("collector finishes");
    assert!(status.success(), "{out}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    let versions: Vec<u64> = summary["policy_versions"]
        .as_array()
        .expect("versions")
        .iter()
        .filter_map(serde_json::Value::as_u64)
        .collect();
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
