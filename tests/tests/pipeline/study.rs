//! `sacnav study`: a tiny study of 2 arms × 2 seeds, SIGKILLed between two runs and inside a
//! training, then started again: nothing finished is redone, the run cut short is trained
//! afresh (the processes its killed supervisor left are stopped first), and the tables are
//! made from the kept results alone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use sacnav_tests::{Proc, bin};

use crate::learner_run::LEARNER_CONFIG;
use crate::run::kill_pid_files;

/// The runs of the tiny study, in the order they run.
const RUNS: [&str; 4] = [
    "rgb-det-seed0",
    "rgb-det-seed1",
    "depth-det-seed0",
    "depth-det-seed1",
];

/// The tiny study: the learner test's small task and network, 60 updates a run, 12
/// validation episodes of 15 steps each with stuck and with sliding collisions.
const STUDY: &str = r#"
base = "base.toml"
seeds = [0, 1]
[budget]
updates = 60
[eval]
split = "validation"
episodes = 12
collisions = ["stuck", "slide"]
[[arm]]
name = "rgb-det"
config.learner.modalities = ["rgb", "mask"]
paper.stuck = { spl = 0.14, sr = 0.14 }
[[arm]]
name = "depth-det"
config.learner.modalities = ["depth", "mask"]
[paper_baselines]
tgt = { spl = 0.32, sr = 0.50 }
"#;

/// Stops what the study's runs left and cleans their shards when the test ends, passed or
/// failed.
struct CleanStudy(PathBuf);

impl Drop for CleanStudy {
    fn drop(&mut self) {
        for name in RUNS {
            let dir = self.0.join(name);
            kill_pid_files(&dir);
            let _ = Command::new(bin("sacnav-replay"))
                .args(["clean", "--dir"])
                .arg(&dir)
                .status();
        }
    }
}

/// `sacnav study` of the tiny study.
fn study_command(file: &Path, runs: &Path, results: &Path) -> Command {
    let bin_dir = bin("sacnav").parent().expect("bin dir").to_path_buf();
    let mut cmd = Command::new(bin("sacnav"));
    cmd.arg("study")
        .arg(file)
        .arg("--dir")
        .arg(runs)
        .arg("--results")
        .arg(results)
        .args(["--envs", "2", "--eval-threads", "2", "--bin-dir"])
        .arg(bin_dir);
    cmd
}

/// Waits (up to `within`) for `ready`, failing with the study's output if it ends first.
fn wait_for(study: &mut Proc, within: Duration, what: &str, ready: impl Fn() -> bool) {
    let deadline = Instant::now() + within;
    while !ready() {
        if !study.is_running() {
            let (status, out) = study.wait_timeout(Duration::from_secs(5)).expect("ended");
            panic!("the study ended ({status}) before {what}:\n{out}");
        }
        assert!(Instant::now() < deadline, "no {what} within {within:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs the study command to its end and fails the test with its error output unless it
/// succeeded.
fn run_ok(cmd: &mut Command) {
    let out = cmd.output().expect("study");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The study's log: events by run.
fn events(results: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(results.join("log.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|v| {
            (
                v["run"].as_str().unwrap_or_default().to_string(),
                v["event"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}

fn count(events: &[(String, String)], run: &str, event: &str) -> usize {
    events
        .iter()
        .filter(|(r, e)| r == run && e == event)
        .count()
}

/// The pids a run directory's pid files name.
fn pids_of(dir: &Path) -> Vec<i32> {
    std::fs::read_dir(dir.join("pids"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| std::fs::read_to_string(e.path()).ok()?.trim().parse().ok())
        .collect()
}

fn alive(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, rest)| rest.trim_start().starts_with('Z'))
        })
        .is_some_and(|zombie| !zombie)
}

#[test]
fn a_killed_study_goes_on_where_it_stopped_and_redoes_nothing_finished() {
    let dir = tempfile::tempdir().expect("temp dir");
    let runs = dir.path().join("runs");
    let results = dir.path().join("results");
    let _cleanup = CleanStudy(runs.clone());
    std::fs::write(
        dir.path().join("base.toml"),
        format!("{LEARNER_CONFIG}[sim]\neval_steps = 15\n"),
    )
    .expect("base config");
    let file = dir.path().join("tiny.toml");
    std::fs::write(&file, STUDY).expect("study file");
    let result = |name: &str| results.join("runs").join(name).join("result.json");

    // Killed between runs: as soon as the first run's result is written.
    let mut study =
        Proc::spawn("study", &mut study_command(&file, &runs, &results)).expect("spawn");
    wait_for(
        &mut study,
        Duration::from_secs(240),
        "the first result",
        || result(RUNS[0]).is_file(),
    );
    study.kill();
    let first = std::fs::read(result(RUNS[0])).expect("first result");
    let baselines: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(results.join("baselines"))
        .expect("baselines")
        .flatten()
        .map(|e| (e.path(), std::fs::read(e.path()).expect("baseline")))
        .collect();
    // 4 baselines × 2 collision modes, and the baselines' config.
    assert_eq!(baselines.len(), 9, "{baselines:?}");

    // Killed inside a run: once the third run's learner has made updates.
    let mut study =
        Proc::spawn("study", &mut study_command(&file, &runs, &results)).expect("spawn");
    let metrics = runs.join(RUNS[2]).join("learner/metrics.jsonl");
    wait_for(
        &mut study,
        Duration::from_secs(300),
        "the third run's updates",
        || std::fs::read_to_string(&metrics).is_ok_and(|t| t.lines().count() >= 3),
    );
    study.kill();
    let second = std::fs::read(result(RUNS[1])).expect("second result");
    assert!(!result(RUNS[2]).exists());
    // The killed supervisor's processes run on (they are in sessions of their own).
    let left = pids_of(&runs.join(RUNS[2]));
    assert!(
        left.iter().any(|&p| alive(p)),
        "nothing of the run left running: {left:?}"
    );

    // Started again, it finishes.
    let mut study =
        Proc::spawn("study", &mut study_command(&file, &runs, &results)).expect("spawn");
    let (status, out) = study
        .wait_timeout(Duration::from_secs(400))
        .expect("the study finishes");
    let study_log = std::fs::read_to_string(runs.join("study.log")).unwrap_or_default();
    assert!(status.success(), "the study failed: {out}\n{study_log}");
    assert!(
        study_log.contains("2 of 4 runs finished before"),
        "{study_log}"
    );
    for pid in left {
        assert!(!alive(pid), "pid {pid} of the killed run still runs");
    }

    // Nothing finished was redone: the same bytes, one `done` a run, one training for the
    // runs that finished before a kill, two for the one killed inside its training.
    assert_eq!(std::fs::read(result(RUNS[0])).expect("result"), first);
    assert_eq!(std::fs::read(result(RUNS[1])).expect("result"), second);
    for (path, bytes) in &baselines {
        assert_eq!(
            &std::fs::read(path).expect("baseline"),
            bytes,
            "{}",
            path.display()
        );
    }
    let log = events(&results);
    for run in RUNS {
        assert_eq!(count(&log, run, "done"), 1, "{run}: {log:?}");
        assert!(result(run).is_file(), "{run}");
    }
    assert_eq!(count(&log, RUNS[0], "train"), 1, "{log:?}");
    assert!(count(&log, RUNS[1], "train") <= 2, "{log:?}");
    assert_eq!(count(&log, RUNS[2], "train"), 2, "{log:?}");
    assert_eq!(count(&log, RUNS[3], "train"), 1, "{log:?}");
    assert_eq!(count(&log, "", "baselines"), 8, "{log:?}");

    // Every run spent the budget; its evaluations kept every episode.
    for run in RUNS {
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(result(run)).expect("result")).expect("JSON");
        assert!(r["updates"].as_u64() >= Some(60), "{r}");
        for mode in ["stuck", "slide"] {
            let eval: serde_json::Value = serde_json::from_slice(
                &std::fs::read(
                    results
                        .join("runs")
                        .join(run)
                        .join(format!("eval-{mode}.json")),
                )
                .expect("eval"),
            )
            .expect("JSON");
            assert_eq!(eval["mode"], mode);
            assert_eq!(
                eval["outcomes"].as_array().map(Vec::len),
                Some(12),
                "{eval}"
            );
            assert_eq!(r["evals"][mode]["episodes"], 12);
        }
        // The run's shards are gone from /dev/shm once it trained.
        if let Ok(shards) = std::fs::read_link(runs.join(run).join("shards")) {
            assert!(!shards.exists(), "{} outlived the run", shards.display());
        }
    }

    // The tables: every arm with both modes over both seeds, the baselines, the paper's
    // figures beside them.
    let table: serde_json::Value =
        serde_json::from_slice(&std::fs::read(results.join("table.json")).expect("table"))
            .expect("JSON");
    assert_eq!(table["runs_done"], 4);
    let arms = table["arms"].as_array().expect("arms");
    let rows: BTreeMap<(String, String), &serde_json::Value> = arms
        .iter()
        .map(|r| {
            (
                (
                    r["arm"].as_str().unwrap_or_default().to_string(),
                    r["mode"].as_str().unwrap_or_default().to_string(),
                ),
                r,
            )
        })
        .collect();
    assert_eq!(rows.len(), 4, "{arms:?}");
    for row in arms {
        assert_eq!(row["seeds"], serde_json::json!([0, 1]), "{row}");
        let spl = &row["spl"];
        let (lo, mean, hi) = (spl["lo"].as_f64(), spl["mean"].as_f64(), spl["hi"].as_f64());
        assert!(lo <= mean && mean <= hi, "{row}");
    }
    assert_eq!(
        rows[&("rgb-det".into(), "stuck".into())]["paper"]["spl"],
        0.14
    );
    assert_eq!(table["baselines"].as_array().map(Vec::len), Some(8));
    let md = std::fs::read_to_string(results.join("table.md")).expect("table.md");
    assert!(md.contains("| rgb-det | stuck | 0, 1 |"), "{md}");
    assert!(
        md.contains("| tgt | stuck |") && md.contains("| 0.32 | 0.50 |"),
        "{md}"
    );
    for png in ["spl-by-distance.png", "learning-curves.png"] {
        assert!(results.join(png).is_file(), "{png}");
    }

    // Once more: nothing is left to do, and the tables come out the same from the results.
    let table_bytes = std::fs::read(results.join("table.json")).expect("table");
    run_ok(&mut study_command(&file, &runs, &results));
    let log_after = events(&results);
    assert_eq!(
        log_after.iter().filter(|(_, e)| e == "train").count(),
        log.iter().filter(|(_, e)| e == "train").count()
    );
    assert_eq!(
        std::fs::read(results.join("table.json")).expect("table"),
        table_bytes
    );
    // --tables-only writes them again from the results alone; a kept config written
    // otherwise but reading as the same config is the same.
    std::fs::remove_file(results.join("table.json")).expect("remove");
    let kept = results.join("runs").join(RUNS[0]).join("config.toml");
    let text = std::fs::read_to_string(&kept).expect("kept config");
    std::fs::write(&kept, format!("# kept with its results\n\n{text}")).expect("rewrite");
    run_ok(study_command(&file, &runs, &results).arg("--tables-only"));
    assert_eq!(
        std::fs::read(results.join("table.json")).expect("table"),
        table_bytes
    );
    assert_eq!(events(&results), log_after, "--tables-only ran something");

    // A person drove 3 of the episodes in the viewer on a run's directory (here: the
    // oracle's outcomes, as a rater who drives as it does): the tables keep the report with
    // the results and set every policy beside it on those episodes.
    let oracle: serde_json::Value = serde_json::from_slice(
        &std::fs::read(results.join("baselines/oracle-stuck.json")).expect("oracle"),
    )
    .expect("JSON");
    let mut driven = oracle.clone();
    driven["policy"] = "human".into();
    driven["rater"] = "ann".into();
    driven["episodes"] = 3.into();
    let first3: Vec<serde_json::Value> = oracle["outcomes"]
        .as_array()
        .expect("outcomes")
        .iter()
        .take(3)
        .cloned()
        .collect();
    driven["outcomes"] = first3.into();
    let rater_dir = runs.join(RUNS[0]).join("report/human/validation-stuck");
    std::fs::create_dir_all(&rater_dir).expect("rater dir");
    let rater_bytes = serde_json::to_vec_pretty(&driven).expect("JSON");
    std::fs::write(rater_dir.join("ann.json"), &rater_bytes).expect("rater report");
    run_ok(study_command(&file, &runs, &results).arg("--tables-only"));
    assert_eq!(
        std::fs::read(results.join("human/validation-stuck/ann.json")).expect("kept"),
        rater_bytes
    );
    let table: serde_json::Value =
        serde_json::from_slice(&std::fs::read(results.join("table.json")).expect("table"))
            .expect("JSON");
    let people = &table["people"][0];
    assert_eq!(people["raters"], serde_json::json!(["ann"]), "{table}");
    assert_eq!(
        (people["episodes"].as_u64(), people["unmatched"].as_u64()),
        (Some(3), Some(0))
    );
    let spl_of = |policy: &str| {
        people["rows"]
            .as_array()
            .and_then(|rows| rows.iter().find(|r| r["policy"] == policy))
            .and_then(|r| r["spl"]["mean"].as_f64())
    };
    assert_eq!(spl_of("human"), spl_of("oracle"), "{people}");
    assert!(spl_of("rgb-det").is_some(), "{people}");
    let md = std::fs::read_to_string(results.join("table.md")).expect("table.md");
    assert!(
        md.contains("3 episodes driven in `sacnav-viewer` by 1 rater (ann)"),
        "{md}"
    );

    // Results of another config of a run are refused, naming the run.
    let changed = STUDY.replace(
        "config.learner.modalities = [\"depth\", \"mask\"]",
        "config.learner.modalities = [\"depth\", \"mask\"]\nconfig.learner.lr = 0.002",
    );
    std::fs::write(&file, changed).expect("study file");
    let out = study_command(&file, &runs, &results)
        .output()
        .expect("study");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("another config of run depth-det-seed0"),
        "{err}"
    );
}
