//! Simulated collectors fill the replay with valid episodes.

use std::process::Command;
use std::time::Duration;

use sacnav_shared::CropBatch;
use sacnav_store::CropSampler;
use sacnav_tests::{Proc, bin, wait_for_status};

use crate::run::Run;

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
