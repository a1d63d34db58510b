//! A simulated collector (or any process) on chosen cores: what the collector figures and the
//! Python package's figures run, the same way.

use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use super::ingest::CollectorOutput;
use crate::{Proc, bin};

/// Frames each timed collector run publishes, over all its environments.
pub const COLLECTOR_FRAMES: u32 = 6000;

/// Whether processes can be pinned here: `taskset` exists and there is more than one core.
pub fn can_pin() -> bool {
    std::thread::available_parallelism().is_ok_and(|n| n.get() > 1)
        && Process::new("taskset")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success())
}

/// `program` on `cores` (a taskset list) when `pinned`, else as it is.
pub fn on_cores(pinned: bool, cores: &str, program: &Path) -> Process {
    if pinned {
        let mut c = Process::new("taskset");
        c.args(["-c", cores]).arg(program);
        c
    } else {
        Process::new(program)
    }
}

/// A sim collector of `envs` environments driven by `policy`, publishing
/// [`COLLECTOR_FRAMES`] frames as ids from 100 into the replay of `dir`, on core 0 with one
/// lavapipe thread (when `pinned`): what it printed.
pub fn sim_collector_run(
    dir: &Path,
    envs: u32,
    policy: &str,
    config: Option<&Path>,
    pinned: bool,
) -> anyhow::Result<CollectorOutput> {
    let mut c = on_cores(pinned, "0", &bin("sacnav-collector"));
    c.args([
        "--source", "sim", "--policy", policy, "--id", "100", "--envs",
    ])
    .arg(envs.to_string())
    .arg("--frames")
    .arg((COLLECTOR_FRAMES / envs).to_string())
    .arg("--dir")
    .arg(dir)
    .env("LP_NUM_THREADS", "1");
    if let Some(config) = config {
        c.arg("--config").arg(config);
    }
    let out = Proc::spawn("sim collector", &mut c)?.wait_success(Duration::from_secs(300))?;
    Ok(serde_json::from_str(out.trim())?)
}
