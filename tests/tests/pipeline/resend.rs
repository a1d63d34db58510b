//! A frame sent twice is stored once: the replay keeps each collector's last stored step and
//! drops a frame at or before it, across its own SIGKILL too.

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

use sacnav_store::committed_unrolls;
use sacnav_tests::{Proc, bin, wait_for_status};

use crate::run::{Run, committed_frames_of, wait_committed};

const ID: u32 = 3;

/// Runs synthetic collector `ID` to the end: `frames` steps from episode `first_episode`
/// (the same frames, bit for bit, each time it is given the same arguments).
fn send(run: &Run, first_episode: u64, frames: u64) {
    let mut cmd = Command::new(bin("sacnav-collector"));
    cmd.args(["--source", "synthetic", "--dir"])
        .arg(run.path())
        .arg("--config")
        .arg(&run.config_path)
        .args(["--id", &ID.to_string()])
        .args(["--frames", &frames.to_string()])
        .args(["--first-episode", &first_episode.to_string()]);
    let mut collector = Proc::spawn("collector", &mut cmd).expect("spawn collector");
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(60))
        .expect("the collector finishes");
    assert!(status.success(), "collector failed: {out}");
}

/// The replay's count of frames it did not store again.
fn duplicates(run: &Run, at_least: u64) -> u64 {
    let status = wait_for_status(run.path(), Duration::from_secs(30), |s| {
        s["duplicates"].as_u64().unwrap_or(0) >= at_least
    })
    .unwrap_or_else(|| panic!("the replay never counted {at_least} duplicates"));
    status["duplicates"].as_u64().unwrap_or(0)
}

/// Every (episode, step) of collector `ID` in the store, with how many times it is there.
fn stored_steps(run: &Run) -> BTreeMap<(u64, u32), u32> {
    let mut steps = BTreeMap::new();
    for u in committed_unrolls(run.path()).expect("store") {
        if u.collector_id != ID {
            continue;
        }
        for k in 0..u.len {
            *steps.entry((u.episode_id, u.first_step + k)).or_insert(0) += 1;
        }
    }
    steps
}

#[test]
fn a_resent_frame_is_stored_once_even_across_a_replay_sigkill() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");

    send(&run, 100, 250);
    wait_committed(run.path(), ID, 250, "the first sending");
    let first = stored_steps(&run);
    assert_eq!(first.len(), 250);
    assert!(first.values().all(|&n| n == 1));

    // The same 250 frames again: every one is a duplicate, nothing new is stored.
    send(&run, 100, 250);
    assert_eq!(duplicates(&run, 250), 250);
    assert_eq!(stored_steps(&run), first);

    // The replay dies and comes back: it knows the last step from what the store kept.
    replay.kill();
    // The dead replay's status file goes, so that what is read next is the new one's.
    std::fs::remove_file(sacnav_shared::RunDir::new(run.path()).status_json())
        .expect("remove the status file");
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true)
        .expect("replay status after the restart");
    send(&run, 100, 250);
    assert_eq!(duplicates(&run, 250), 250);
    assert_eq!(stored_steps(&run), first);

    // A longer sending of the same stream: its first 250 frames are dropped, the next 150
    // stored after them, each step once.
    send(&run, 100, 400);
    wait_committed(run.path(), ID, 400, "the longer sending");
    assert_eq!(duplicates(&run, 500), 500);
    let all = stored_steps(&run);
    assert_eq!(all.len(), 400);
    assert!(all.values().all(|&n| n == 1), "a step stored twice");
    assert!(first.keys().all(|k| all.contains_key(k)));
    assert_eq!(committed_frames_of(run.path(), ID), 400);
    replay.stop(Duration::from_secs(10)).expect("replay stops");
    let (clean, report) = run.verify();
    assert!(clean, "{report}");
}
