//! SIGKILL of collectors and of the replay while a reader samples: nothing committed is lost or
//! torn, and collectors left without a replay wait for the next one without spinning.

use std::collections::HashMap;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use sacnav_shared::{RunDir, RunIpc, SplitMix64};
use sacnav_store::committed_unrolls;
use sacnav_tests::{Proc, ProcUsage, bin, read_status, wait_for_status};

use crate::checking_sampler::checking_sampler;
use crate::run::{Run, assert_still_stored, run_hostile};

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
            // Without a replay the collectors wait for one (past the 500 ms send timeout they
            // have cleaned up the dead one): they neither spin nor grow.
            std::thread::sleep(Duration::from_millis(1500));
            let waiting: Vec<_> = collectors.iter().map(|c| ProcUsage::of(c.pid())).collect();
            std::thread::sleep(Duration::from_secs(2));
            for (c, before) in collectors.iter().zip(waiting) {
                let (Some(before), Some(after)) = (before, ProcUsage::of(c.pid())) else {
                    panic!("collector {} exited while the replay was dead", c.pid());
                };
                let cpu = after.cpu.saturating_sub(before.cpu);
                assert!(
                    cpu < Duration::from_millis(200),
                    "a collector without a replay used {cpu:?} of CPU in 2 s"
                );
                assert!(
                    after.rss_bytes <= before.rss_bytes + (1 << 20),
                    "a collector without a replay grew from {} to {} bytes",
                    before.rss_bytes,
                    after.rss_bytes
                );
            }
            std::fs::remove_file(RunDir::new(run.path()).status_json()).expect("remove old status");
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
            assert_still_stored(run.path(), &snapshot, "before the replay kill");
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
    let report = run_hostile(
        run.path(),
        &run.config_path,
        &["--id", "99", "--count", "70"],
        Duration::from_secs(30),
    );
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
