//! Frames through the bridge: a collector in its own iceoryx2 domain (another run directory,
//! as on another machine), `sacnav-bridge export` → zenoh over loopback TCP →
//! `sacnav-bridge import` → the replay.

use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use anyhow::{Context, bail, ensure};
use sacnav_shared::RunDir;

use super::ingest::{CollectorOutput, clean};
use super::report::BridgeFigures;
use crate::{Proc, bin, free_tcp_port, read_json, read_status, wait_for_status};

/// The collector ids the benchmark's export carries.
const IDS: &str = "0..4";

/// Runs a replay and the import in `base/bridge-replay`, the export and one collector sending
/// `frames` as fast as it can in `base/bridge-collectors`, and measures what the replay stored.
pub fn bridge_run(base: &Path, frames: u64) -> anyhow::Result<BridgeFigures> {
    let replay_dir = base.join("bridge-replay");
    let remote_dir = base.join("bridge-collectors");
    for d in [&replay_dir, &remote_dir] {
        clean(d);
        std::fs::create_dir_all(d)?;
    }
    let port = free_tcp_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let run_name = format!("bench-{}", std::process::id());
    let mut replay = Proc::spawn(
        "replay",
        Process::new(bin("sacnav-replay"))
            .args(["run", "--dir"])
            .arg(&replay_dir),
    )?;
    wait_for_status(&replay_dir, Duration::from_secs(60), |_| true)
        .context("replay did not start")?;
    let mut import = Proc::spawn(
        "import",
        Process::new(bin("sacnav-bridge"))
            .args(["import", "--dir"])
            .arg(&replay_dir)
            .args(["--listen", &endpoint, "--run", &run_name, "--plain-tcp"]),
    )?;
    let mut export = Proc::spawn(
        "export",
        Process::new(bin("sacnav-bridge"))
            .args(["export", "--dir"])
            .arg(&remote_dir)
            .args(["--connect", &endpoint, "--run", &run_name, "--ids", IDS])
            .arg("--plain-tcp"),
    )?;
    let export_status = RunDir::new(&remote_dir).bridge_export_json();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while read_json(&export_status).is_none_or(|s| s["state"] != "running") {
        ensure!(export.is_running(), "the export exited");
        ensure!(
            std::time::Instant::now() < deadline,
            "the import did not admit the export"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut collector = Proc::spawn(
        "collector",
        Process::new(bin("sacnav-collector"))
            .arg("--dir")
            .arg(&remote_dir)
            .args(["--id", "0", "--frames", &frames.to_string()]),
    )?;
    let out = collector.wait_success(Duration::from_secs(600))?;
    let sent = serde_json::from_str::<CollectorOutput>(out.trim())?.frames;
    let stored = wait_for_status(&replay_dir, Duration::from_secs(60), |s| {
        s["frames"].as_u64() >= Some(sent)
    })
    .or_else(|| read_status(&replay_dir))
    .context("no replay status")?;
    export.stop(Duration::from_secs(10));
    import.stop(Duration::from_secs(10));
    replay.stop(Duration::from_secs(20));
    clean(&remote_dir);
    let frames_stored = stored["frames"].as_u64().unwrap_or(0);
    let secs = (stored["last_frame_unix_ns"].as_u64().unwrap_or(0) as f64
        - stored["first_frame_unix_ns"].as_u64().unwrap_or(0) as f64)
        / 1e9;
    if secs <= 0.0 {
        bail!(
            "the replay stored no bridged frames in {}",
            replay_dir.display()
        );
    }
    Ok(BridgeFigures {
        collectors: 1,
        frames_per_s: frames_stored as f64 / secs,
        gbps: stored["bytes"].as_f64().unwrap_or(0.0) / secs / 1e9,
        lost: sent.saturating_sub(frames_stored),
        invalid: stored["invalid"].as_u64().unwrap_or(0),
        vs_direct_ingest: f64::NAN,
    })
}
