//! The learner: killed mid-run it resumes from its newest complete checkpoint; collectors act with the weights it publishes.

use std::time::{Duration, Instant};

use sacnav_shared::{CheckpointDir, RunDir, SplitMix64};

use crate::learner_run::{
    LEARNED_COLLECTOR, LEARNER_CONFIG, LearnerRun, assert_acted_with_published_weights,
    complete_checkpoints,
};

/// A sim collector of two environments, no camera, acting with the weights the run publishes,
/// until `limit` (`["--frames", N]` or `["--seconds", S]`).
fn learned_collector(run: &LearnerRun, limit: [&str; 2]) -> sacnav_tests::Proc {
    let mut args = LEARNED_COLLECTOR.to_vec();
    args.extend(limit);
    run.spawn("sacnav-collector", &args)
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
    let checkpoints = RunDir::new(&run_dir).checkpoints();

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
    let fake = checkpoints.join(CheckpointDir::name(999_999_999_999));
    std::fs::create_dir_all(&fake).expect("fake");
    std::fs::write(CheckpointDir::new(&fake).critic(), b"half written").expect("fake file");
    let tmp = checkpoints.join(format!(
        "{}{}",
        CheckpointDir::TMP_PREFIX,
        CheckpointDir::name(999_999_999_998)
    ));
    std::fs::create_dir_all(&tmp).expect("tmp");
    std::fs::write(CheckpointDir::new(&tmp).complete_marker(), b"x").expect("tmp marker");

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
    let metrics = std::fs::read_to_string(RunDir::new(&run_dir).metrics_file()).expect("metrics");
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
    let metrics = RunDir::new(&run.run_dir).metrics_file();
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::read_to_string(&metrics).map_or(0, |m| m.lines().count()) < 2 {
        assert!(Instant::now() < deadline, "the learner never trained");
        assert!(learner.is_running(), "the learner exited");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Two environments acting with the learned policy: random until the first weights come,
    // then the newest weights at every episode start.
    let mut collector = learned_collector(&run, ["--frames", "1500"]);
    // About 2 s on an idle machine, 23 s with six copies of this test at once; a collector
    // once stalled here while the replay slept on a wake-up with no timeout (since fixed).
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(240))
        .unwrap_or_else(|| {
            panic!(
                "the learned collector did not finish in 240 s; the replay's status: {:?}",
                sacnav_tests::read_status(&run.run_dir)
            )
        });
    assert!(status.success(), "{out}");
    assert_acted_with_published_weights(&out, &mut learner);
}

#[test]
fn a_served_policy_drives_rendering_collectors_in_one_batch_and_every_frame_verifies() {
    let run = LearnerRun::start(LEARNER_CONFIG);
    // The untrained network, served as the learner serves its weights.
    let mut server = run.spawn("sacnav-learner", &["publish"]);
    let mut collector = run.spawn(
        "sacnav-collector",
        &[
            "--source", "sim", "--policy", "learned", "--envs", "3", "--frames", "250",
        ],
    );
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(240))
        .expect("collector finishes");
    assert!(status.success(), "{out}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(summary["frames"], 750, "{summary}");
    assert_eq!(
        summary["policy_versions"],
        serde_json::json!([1, 1, 1]),
        "every environment acted with the served weights: {summary}"
    );
    let (status, out) = server.stop(Duration::from_secs(20)).expect("server stops");
    assert!(status.success(), "{out}");
    let served: serde_json::Value = serde_json::from_str(out.trim()).expect("server summary");
    assert_eq!(served["version"], 1, "{served}");
    assert!(served["checkpoint"].is_null(), "{served}");
    // The frames' images are the observations the batch rendered for the policy; their
    // checksums and the index must hold.
    let deadline = Instant::now() + Duration::from_secs(30);
    let report = loop {
        let out = std::process::Command::new(sacnav_tests::bin("sacnav-replay"))
            .args(["verify", "--dir"])
            .arg(&run.run_dir)
            .output()
            .expect("verify");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("verify report");
        if report["frames"].as_u64() >= Some(750) || Instant::now() > deadline {
            break report;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(report["bad_frames"], 0, "{report}");
    assert_eq!(report["frames"], 750, "every frame committed: {report}");
}

/// A tmpfs of `bytes` mounted over `dir` while it lives (tests that run as root only).
struct SmallDisk(std::path::PathBuf);

impl SmallDisk {
    /// Mounts it, or `None` where this process may not mount (not root, no tmpfs).
    fn mount(dir: &std::path::Path, bytes: u64) -> Option<Self> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = std::process::Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={bytes},mode=0700"),
                "tmpfs",
            ])
            .arg(dir)
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Self(dir.to_path_buf()))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg("-l")
            .arg(&self.0)
            .status();
    }
}

/// The learner with `args` (then the run's dir and config), its standard error kept in a
/// file of the run: (exit status, stdout, stderr).
fn learner_with_stderr(
    run: &LearnerRun,
    args: &[&str],
    name: &str,
) -> (std::process::ExitStatus, String, String) {
    let err_path = run.run_dir.join(format!("{name}.stderr"));
    let err = std::fs::File::create(&err_path).expect("stderr file");
    let mut cmd = run.command("sacnav-learner", args);
    cmd.stderr(err);
    let mut learner = sacnav_tests::Proc::spawn(name, &mut cmd).expect("spawn learner");
    let (status, out) = learner
        .wait_timeout(Duration::from_secs(180))
        .expect("the learner finishes");
    (
        status,
        out,
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

/// Checkpoints carry the checksum of every file: a changed or truncated file is refused by
/// `eval --checkpoint` with its name, `--resume` passes over a damaged newest checkpoint to the
/// one before it, and a disk that fills up while checkpointing leaves the newest complete
/// checkpoint intact, and the learner says which it is.
#[test]
fn damaged_checkpoints_are_refused_and_a_full_disk_leaves_the_newest_intact() {
    let run = LearnerRun::start(LEARNER_CONFIG);
    let mut collector = run.spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--rate", "400"],
    );
    let checkpoints = RunDir::new(&run.run_dir).checkpoints();
    let (status, out, err) = learner_with_stderr(&run, &["run", "--updates", "6"], "first");
    assert!(status.success(), "{out}{err}");
    let kept = complete_checkpoints(&checkpoints);
    assert_eq!(
        kept.iter().map(|c| c.0).collect::<Vec<_>>(),
        [4, 6],
        "{kept:?}"
    );
    let (older, newest) = (kept[0].1.clone(), kept[1].1.clone());

    let eval = |ckpt: &std::path::Path| {
        std::process::Command::new(sacnav_tests::bin("sacnav-eval"))
            .args([
                "--policy",
                "learned",
                "--episodes-per-floor",
                "1",
                "--config",
            ])
            .arg(&run.config_path)
            .arg("--checkpoint")
            .arg(ckpt)
            .output()
            .expect("eval")
    };
    let actor = CheckpointDir::new(&newest).actor();
    let good = std::fs::read(&actor).expect("actor record");
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x04;
    std::fs::write(&actor, &flipped).expect("flip a bit");
    let out = eval(&newest);
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a changed checkpoint was evaluated");
    assert!(
        text.contains("damaged checkpoint file") && text.contains("actor.bpk"),
        "{text}"
    );
    let critic = CheckpointDir::new(&older).critic();
    let whole = std::fs::read(&critic).expect("critic record");
    std::fs::write(&critic, &whole[..whole.len() / 3]).expect("truncate");
    let out = eval(&older);
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "a truncated checkpoint was evaluated"
    );
    assert!(
        text.contains("critic.bpk") && text.contains("bytes"),
        "{text}"
    );

    // Both damaged: --resume refuses to start afresh over them.
    let (status, out, err) =
        learner_with_stderr(&run, &["run", "--resume", "--updates", "8"], "all-damaged");
    assert!(!status.success(), "{out}");
    assert!(err.contains("every one of the 2 checkpoints"), "{err}");
    // The older one mended: --resume passes over the damaged newest to it.
    std::fs::write(&critic, &whole).expect("mend");
    let (status, out, err) =
        learner_with_stderr(&run, &["run", "--resume", "--updates", "8"], "resume");
    assert!(status.success(), "{out}{err}");
    assert!(
        err.contains("not resuming from") && err.contains("actor.bpk"),
        "{err}"
    );
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(
        summary["resumed_from"].as_str(),
        older.to_str(),
        "{summary}"
    );
    assert_eq!(summary["updates"], 8, "{summary}");

    // A disk with room for one checkpoint and a half.
    let (_, sized) = complete_checkpoints(&checkpoints)
        .pop()
        .expect("a checkpoint");
    let size: u64 = std::fs::read_dir(&sized)
        .expect("checkpoint")
        .filter_map(|e| e.ok()?.metadata().ok())
        .map(|m| m.len().div_ceil(4096) * 4096)
        .sum();
    let disk_dir = run.run_dir.join("small-disk");
    let Some(_disk) = SmallDisk::mount(&disk_dir, size * 3 / 2) else {
        eprintln!("not root: the full-disk half of this test needs to mount a tmpfs");
        return;
    };
    std::fs::remove_dir_all(&checkpoints).expect("old checkpoints");
    std::os::unix::fs::symlink(&disk_dir, &checkpoints).expect("checkpoints on the small disk");
    let (status, out, err) = learner_with_stderr(&run, &["run", "--updates", "8"], "full");
    assert!(
        !status.success(),
        "checkpoints of {size} bytes on a disk of {}: {out}",
        size * 3 / 2
    );
    assert!(err.contains("No space left"), "{err}");
    let first = checkpoints.join(CheckpointDir::name(2));
    assert!(
        err.contains(&format!(
            "the newest complete checkpoint, {}, is intact",
            first.display()
        )),
        "{err}"
    );
    assert_eq!(
        complete_checkpoints(&checkpoints)
            .iter()
            .map(|c| c.0)
            .collect::<Vec<_>>(),
        [2]
    );
    CheckpointDir::new(&first)
        .verify()
        .expect("the newest complete checkpoint verifies");
    let left: Vec<_> = std::fs::read_dir(&disk_dir)
        .expect("small disk")
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    assert_eq!(
        left.len(),
        1,
        "a half-written checkpoint was left: {left:?}"
    );
    collector.stop(Duration::from_secs(10));
}

/// Bad policy-weight blobs sent to a learned collector (a changed copy under its old checksum,
/// truncated copies and random bytes sealed anew, all for the collector's network) are refused
/// and counted, and the collector acts on with the weights it had.
#[test]
fn a_collector_refuses_bad_weight_blobs_and_acts_on_with_the_weights_it_had() {
    let run = LearnerRun::start(LEARNER_CONFIG);
    let mut server = run.spawn("sacnav-learner", &["publish"]);
    let mut collector = learned_collector(&run, ["--seconds", "12"]);
    std::thread::sleep(Duration::from_secs(3));
    let bad = 30;
    let sent = crate::run::run_hostile(
        &run.run_dir,
        &run.config_path,
        &["--weights", "--seed", "3", "--count", &bad.to_string()],
        Duration::from_secs(90),
    );
    for kind in ["changed", "truncated_sealed", "random_sealed"] {
        assert_eq!(sent["by_kind"][kind], bad / 3, "{sent}");
    }
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(120))
        .expect("collector finishes");
    assert!(status.success(), "{out}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(
        summary["policy_versions"],
        serde_json::json!([1, 1]),
        "a bad blob was taken for weights: {summary}"
    );
    // Every blob the collector saw was refused (it looks for new weights at every step, far
    // more often than one every 100 ms).
    assert!(
        summary["weights_refused"].as_u64() >= Some(bad * 9 / 10),
        "{summary}"
    );
    assert!(summary["frames"].as_u64() > Some(500), "{summary}");
    let (status, _) = server.stop(Duration::from_secs(20)).expect("server stops");
    assert!(status.success());
}
