//! `learner.sample_ratio` held by real processes: a fast collector waits for a slow learner, a
//! slow collector holds a fast learner back, and the ratio stays inside its band both ways.

use std::time::{Duration, Instant};

use sacnav_shared::{CountView, RunDir};
use sacnav_store::StoreCounterView;

use crate::learner_run::{LEARNER_CONFIG, LearnerRun};

/// Sampled steps per inserted step, the slack in inserted steps and the steps stored before
/// training; one update samples 4 × 8 = 32 steps.
const RATIO: f64 = 2.0;
const SLACK: u64 = 100;
const MIN_STORED: u64 = 100;
/// Steps a synthetic collector may have stored but not committed (one unroll,
/// replay.max_unroll).
const UNCOMMITTED: u64 = 100;

/// The tests' learner config with the ratio, checkpointing only at the end (a checkpoint
/// every 2 updates would make this learner slower than its collectors).
fn config() -> String {
    let config = LEARNER_CONFIG.replace("checkpoint_every = 2", "checkpoint_every = 1000");
    assert_ne!(config, LEARNER_CONFIG);
    format!("{config}sample_ratio = {RATIO}\nsample_ratio_slack = {SLACK}\n")
}

/// Every metrics line of the run, as (sampled, inserted, seconds waited since the line
/// before), and the seconds the training took.
fn metrics(run: &LearnerRun) -> (Vec<(u64, u64, f64)>, f64) {
    let text = std::fs::read_to_string(RunDir::new(&run.run_dir).metrics_file()).expect("metrics");
    let mut before = 0.0;
    let lines = text
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a metrics line");
            let seconds = v["seconds"].as_f64().expect("seconds");
            let window = seconds - std::mem::replace(&mut before, seconds);
            (
                v["sampled_steps"].as_u64().expect("sampled_steps"),
                v["inserted_steps"].as_u64().expect("inserted_steps"),
                v["wait_fraction"].as_f64().expect("wait_fraction") * window,
            )
        })
        .collect();
    (lines, before)
}

/// The learner never sampled more than the band allows.
fn assert_under_band(lines: &[(u64, u64, f64)]) {
    for &(sampled, inserted, _) in lines {
        let high = RATIO * (inserted.saturating_sub(MIN_STORED) + SLACK) as f64;
        assert!(
            sampled as f64 <= high,
            "{sampled} sampled of {inserted} inserted is above {high}"
        );
    }
}

fn learner_summary(run: &LearnerRun, updates: u64) -> serde_json::Value {
    let mut learner = run.spawn(
        "sacnav-learner",
        &["run", "--updates", &updates.to_string()],
    );
    let (status, out) = learner
        .wait_timeout(Duration::from_secs(180))
        .expect("the learner finishes");
    assert!(status.success(), "{out}");
    serde_json::from_str(out.trim()).expect("learner summary")
}

#[test]
fn a_fast_collector_waits_for_a_slow_learner_and_a_slow_collector_holds_a_fast_one_back() {
    // A collector as fast as it goes against the learner.
    let run = LearnerRun::start(&config());
    let mut collector = run.spawn("sacnav-collector", &["--source", "synthetic"]);
    let summary = learner_summary(&run, 30);
    assert_eq!(summary["updates"].as_u64(), Some(30), "{summary}");
    let (lines, _) = metrics(&run);
    assert_under_band(&lines);
    // With the learner stopped, the collector fills the store to the band's edge and waits
    // there.
    let counter = CountView::open(&RunDir::new(&run.run_dir).sample_counter())
        .expect("the counter")
        .expect("the learner created it");
    assert_eq!(counter.get(), 30 * 32);
    let edge = MIN_STORED + SLACK + (counter.get() as f64 / RATIO) as u64;
    let store = StoreCounterView::open(&run.run_dir).expect("the store");
    let deadline = Instant::now() + Duration::from_secs(20);
    while store.counters().committed_frames + UNCOMMITTED < edge {
        assert!(
            Instant::now() < deadline,
            "{:?} never reached {edge}",
            store.counters()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    let held = store.counters().committed_frames;
    assert!(
        held <= edge + UNCOMMITTED,
        "the collector went on to {held} past the band's edge {edge}"
    );
    // What the collector paced itself by: the replay's count of committed frames, the store's.
    let inserted = CountView::open(&RunDir::new(&run.run_dir).insert_counter())
        .expect("the replay's count")
        .expect("the replay created it");
    assert_eq!(inserted.get(), store.counters().committed_frames);
    let (status, out) = collector
        .stop(Duration::from_secs(20))
        .expect("the collector stops");
    assert!(status.success(), "{out}");
    let collected: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert!(
        collected["paced_s"].as_f64() > Some(0.4),
        "the collector waited for the learner: {collected}"
    );
    drop(run);

    // A collector of 25 steps a second, 50 sampled steps' worth: one and a half updates a
    // second, where the learner could make several.
    let run = LearnerRun::start(&config());
    let mut slow = run.spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--rate", "25"],
    );
    let summary = learner_summary(&run, 20);
    assert_eq!(summary["updates"].as_u64(), Some(20), "{summary}");
    let (lines, seconds) = metrics(&run);
    assert_under_band(&lines);
    // 20 updates (640 sampled steps) need 640 / 2 − 100 + 100 = 320 inserted steps, about
    // 13 s of this collector; past its first 200 sampled steps the learner mostly waits.
    let waited = lines.iter().map(|l| l.2).sum::<f64>() / seconds;

    assert!(
        waited > 0.5,
        "the learner waited {waited} of the time: {lines:?} {summary}"
    );

    let (status, out) = slow
        .stop(Duration::from_secs(20))
        .expect("the collector stops");
    assert!(status.success(), "{out}");
    let collected: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(collected["paced_s"].as_f64(), Some(0.0), "{collected}");
}
