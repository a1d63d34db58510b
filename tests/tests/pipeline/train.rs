//! `scripts/train.sh`: training with held-out evaluations, then the final table and the report.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use sacnav_shared::RunDir;
use sacnav_tests::{Proc, bin};

use crate::learner_run::LEARNER_CONFIG;
use crate::tensorboard::{assert_scalars, expected_from_json_lines, tensorboard_scalars};

/// `sacnav-replay clean` of a run directory when the test ends, passed or failed: its shards
/// live on /dev/shm, outside the temporary directory.
struct CleanRun(PathBuf);

impl Drop for CleanRun {
    fn drop(&mut self) {
        let _ = Command::new(bin("sacnav-replay"))
            .args(["clean", "--dir"])
            .arg(&self.0)
            .status();
    }
}

#[test]
fn train_sh_trains_evaluates_and_leaves_a_report() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cleanup = CleanRun(dir.path().join("run"));
    let config = dir.path().join("train.toml");
    // The learner test's small network and frequent checkpoints; short evaluation episodes.
    std::fs::write(&config, format!("{LEARNER_CONFIG}[sim]\neval_steps = 15\n")).expect("config");
    let run = RunDir::new(dir.path().join("run"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/train.sh");
    let bin_dir = bin("sacnav-report")
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let train = |run: &RunDir| {
        let mut cmd = Command::new("bash");
        cmd.arg(&script)
            .args([
                "--seconds",
                "40",
                "--collectors",
                "1",
                "--envs",
                "2",
                "--evals",
                "3",
            ])
            .args(["--heldout-episodes", "1", "--final-episodes", "1", "--dir"])
            .arg(run.root())
            .arg("--config")
            .arg(&config)
            .env("SACNAV_BIN", &bin_dir);
        cmd
    };
    let mut proc = Proc::spawn("train.sh", &mut train(&run)).expect("spawn train.sh");
    let (status, out) = proc
        .wait_timeout(Duration::from_secs(240))
        .expect("train.sh finishes");
    let log = std::fs::read_to_string(run.launch_log()).unwrap_or_default();
    assert!(status.success(), "train.sh failed: {out}\n{log}");

    let lines = |path: &Path| {
        std::fs::read_to_string(path)
            .unwrap_or_default()
            .lines()
            .count()
    };
    assert!(lines(&run.progress_file()) >= 3, "{out}");
    let held_out = lines(&run.heldout_file());
    assert!(held_out >= 1, "no held-out evaluation: {out}\n{log}");
    let finals: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.final_json()).expect("final.json"))
            .expect("final.json is JSON");
    assert_eq!(
        finals["time_to_sr"].as_array().map(Vec::len),
        Some(3),
        "final.json times 3 held-out success rates"
    );
    let policies: Vec<&str> = finals["reports"]
        .as_array()
        .expect("a list of reports")
        .iter()
        .filter_map(|r| r["policy"].as_str())
        .collect();
    // The best held-out checkpoint, the newest too if it is another, then the baselines.
    assert_eq!(policies.first(), Some(&"learned"));
    assert_eq!(
        policies[policies.len() - 4..],
        ["random", "roomba", "tgt", "oracle"]
    );
    assert!(
        policies.len() == 5 || policies[1] == "learned-last",
        "{policies:?}"
    );
    assert!(run.curve_png().is_file());
    let index = std::fs::read_to_string(run.report_index()).expect("index.md");
    assert!(
        index.contains("![learning curve](curve.png)") && index.contains("| learned | test |"),
        "{index}"
    );
    // Videos of the learned policy's first four final episodes, shown on the page.
    for k in 0..4 {
        let gif = format!("episode-{k:03}.gif");
        assert!(run.report_episodes().join(&gif).is_file(), "no {gif}");
        assert!(index.contains(&format!("(episodes/{gif})")), "{index}");
    }
    assert!(!run.report_episodes().join("episode-004.gif").exists());
    // Held-out evaluations made while it trained show in the launcher's status line.
    if held_out >= 2 {
        assert!(out.contains("held-out SR"), "{out}");
    }

    // TensorBoard shows every learner metric, the held-out curve and the collectors'
    // progress, each point as the JSON lines have it.
    let learner = tensorboard_scalars(&run.learner());
    let expected = expected_from_json_lines(&run.metrics_file(), "learner", "updates", None);
    for tag in [
        "learner/critic_loss",
        "learner/alpha",
        "learner/entropy",
        "learner/q_mean",
    ] {
        assert!(expected.get(tag).is_some_and(|p| !p.is_empty()), "{tag}");
    }
    assert_scalars(&learner, &expected);
    assert_eq!(learner.len(), expected.len(), "{:?}", learner.keys());
    let report = tensorboard_scalars(&run.report());
    let heldout = expected_from_json_lines(
        &run.heldout_file(),
        "heldout",
        "updates",
        Some(&["sr", "spl"]),
    );
    assert_eq!(heldout["heldout/sr"].len(), held_out);
    assert_scalars(&report, &heldout);
    let fields = [
        "recent_success_rate",
        "recent_mean_return",
        "episodes",
        "frames",
    ];
    let progress =
        expected_from_json_lines(&run.progress_file(), "collectors", "updates", Some(&fields));
    assert!(progress["collectors/frames"].len() >= 3);
    assert_scalars(&report, &progress);

    // A directory that holds a run is refused.
    let out = train(&run).output().expect("train.sh");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("already holds a run"));

    // Cleaning the finished run leaves nothing of it in /dev/shm.
    let shards = std::fs::read_link(run.shards()).expect("the shards link to /dev/shm");
    assert!(shards.is_dir(), "{}", shards.display());
    drop(cleanup);
    assert!(!shards.exists(), "{} outlived clean", shards.display());
}

/// `scripts/train.sh` on `run` with `config` for `seconds`, on the built binaries.
fn train_command(run: &RunDir, config: &Path, seconds: u32) -> Command {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/train.sh");
    let bin_dir = bin("sacnav-report")
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let mut cmd = Command::new("bash");
    cmd.arg(&script)
        .args(["--seconds", &seconds.to_string(), "--envs", "2"])
        .args(["--heldout-episodes", "1", "--final-episodes", "1", "--dir"])
        .arg(run.root())
        .arg("--config")
        .arg(config)
        .env("SACNAV_BIN", &bin_dir);
    cmd
}

/// Ctrl-C (here SIGTERM) ends the training early, and the final evaluation and the report
/// still follow; a second one skips them (exit status 130) and still stops every process of
/// the run in order.
#[test]
fn train_sh_stops_early_on_an_interrupt_and_skips_the_report_on_a_second() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = dir.path().join("train.toml");
    std::fs::write(&config, format!("{LEARNER_CONFIG}[sim]\neval_steps = 15\n")).expect("config");

    let once = RunDir::new(dir.path().join("once"));
    let _clean_once = CleanRun(once.root().to_path_buf());
    let mut proc =
        Proc::spawn("train.sh", &mut train_command(&once, &config, 600)).expect("spawn train.sh");
    let deadline = std::time::Instant::now() + Duration::from_secs(180);
    while sacnav_shared::complete_checkpoints(&once.checkpoints())
        .unwrap_or_default()
        .is_empty()
    {
        assert!(std::time::Instant::now() < deadline, "no checkpoint");
        assert!(proc.is_running(), "train.sh exited early");
        std::thread::sleep(Duration::from_millis(200));
    }
    proc.signal(libc::SIGTERM);
    let (status, out) = proc
        .wait_timeout(Duration::from_secs(240))
        .expect("train.sh finishes after an interrupt");
    let log = std::fs::read_to_string(once.launch_log()).unwrap_or_default();
    assert!(status.success(), "{out}\n{log}");
    assert!(log.contains("stopping the training early"), "{log}");
    assert!(
        once.final_json().is_file() && once.report_index().is_file(),
        "{log}"
    );
    assert!(
        std::fs::read_dir(once.pids())
            .expect("pids")
            .next()
            .is_none(),
        "pid files left"
    );

    let twice = RunDir::new(dir.path().join("twice"));
    let _clean_twice = CleanRun(twice.root().to_path_buf());
    let mut proc =
        Proc::spawn("train.sh", &mut train_command(&twice, &config, 600)).expect("spawn train.sh");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(twice.launch_log())
        .unwrap_or_default()
        .contains("collectors started")
    {
        assert!(
            std::time::Instant::now() < deadline,
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    proc.signal(libc::SIGTERM);
    std::thread::sleep(Duration::from_millis(500));
    proc.signal(libc::SIGTERM);
    let (status, out) = proc
        .wait_timeout(Duration::from_secs(120))
        .expect("train.sh exits after a second interrupt");
    let log = std::fs::read_to_string(twice.launch_log()).unwrap_or_default();
    assert_eq!(status.code(), Some(130), "{out}\n{log}");
    assert!(log.contains("interrupted again"), "{log}");
    assert!(!twice.final_json().exists(), "the report was not skipped");
    assert!(
        std::fs::read_dir(twice.pids())
            .expect("pids")
            .next()
            .is_none(),
        "pid files left: a process of the run outlived train.sh"
    );
}
