//! Mismatched layouts and bad configs are refused, naming both sides.

use std::process::Command;
use std::time::Duration;

use sacnav_tests::{bin, wait_for_status};

use crate::run::Run;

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
