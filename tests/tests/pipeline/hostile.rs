//! Hostile input: thousands of valid frames, each changed by a seeded random mutation, sent into
//! the replay's service of a collector: every one is counted as invalid with its reason, none
//! is stored, and the replay goes on storing a good collector's frames.

use std::time::Duration;

use sacnav_store::committed_unrolls;
use sacnav_tests::{read_status, wait_for_status};

use crate::run::{Run, run_hostile};

/// Mutated frames sent.
const MUTATED: u64 = 3000;

#[test]
fn thousands_of_mutated_frames_are_each_refused_with_a_reason_and_none_is_stored() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    let mut good = run.collector(0, 1000);
    let sent = run_hostile(
        run.path(),
        &run.config_path,
        &[
            "--id",
            "5",
            "--mutate",
            "--seed",
            "7",
            "--count",
            &MUTATED.to_string(),
        ],
        Duration::from_secs(120),
    );
    assert_eq!(sent["sent"], MUTATED, "{sent}");
    for kind in [
        "bit_flips",
        "overwritten_bytes",
        "header_byte",
        "other_header",
    ] {
        assert!(
            sent["by_kind"][kind].as_u64() > Some(100),
            "few {kind}: {sent}"
        );
    }

    let s = wait_for_status(run.path(), Duration::from_secs(20), |s| {
        s["invalid"].as_u64() >= Some(MUTATED)
    })
    .unwrap_or_else(|| {
        panic!(
            "not every mutated frame was counted: {:?}",
            read_status(run.path())
        )
    });
    std::thread::sleep(Duration::from_millis(300));
    let s = read_status(run.path()).unwrap_or(s);
    assert_eq!(s["invalid"], MUTATED, "{s}");
    let by_reason = s["invalid_by_reason"].as_object().expect("reasons");
    let counted: u64 = by_reason
        .values()
        .filter_map(serde_json::Value::as_u64)
        .sum();
    assert_eq!(counted, MUTATED, "a refused frame without its reason: {s}");
    assert!(
        by_reason
            .get("checksum")
            .and_then(serde_json::Value::as_u64)
            > Some(MUTATED / 2),
        "{s}"
    );
    assert!(
        by_reason.len() >= 4,
        "mutations should trip several checks: {s}"
    );

    assert!(replay.is_running(), "the replay died");
    let frames = s["frames"].as_u64().unwrap_or(0);
    wait_for_status(run.path(), Duration::from_secs(20), |s| {
        s["frames"].as_u64() > Some(frames + 500)
    })
    .expect("the good collector's frames are still stored");
    let (status, _) = good.stop(Duration::from_secs(10)).expect("collector stops");
    assert!(status.success());
    let (status, _) = replay.stop(Duration::from_secs(20)).expect("replay stops");
    assert!(status.success());
    let unrolls = committed_unrolls(run.path()).expect("store");
    assert!(!unrolls.is_empty());
    assert!(
        unrolls.iter().all(|u| u.collector_id == 0),
        "a mutated frame was stored"
    );
    let (ok, report) = run.verify();
    assert!(ok, "{report}");
}
