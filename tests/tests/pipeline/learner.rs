//! The learner: killed mid-run it resumes from its newest complete checkpoint; collectors act with the weights it publishes.

use std::time::{Duration, Instant};

use sacnav_shared::{CheckpointDir, RunDir, SplitMix64};

use crate::learner_run::{LEARNER_CONFIG, LearnerRun, complete_checkpoints};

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
