//! Reading the replay's status file.

use std::path::Path;
use std::time::{Duration, Instant};

/// The replay's latest status (`<dir>/replay-status.json`), if it has written one.
pub fn read_status(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(sacnav_shared::RunDir::new(dir).status_json()).ok()?;
    serde_json::from_str(&text).ok()
}

/// Waits up to `timeout` for a status that satisfies `pred`.
pub fn wait_for_status(
    dir: &Path,
    timeout: Duration,
    mut pred: impl FnMut(&serde_json::Value) -> bool,
) -> Option<serde_json::Value> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(s) = read_status(dir)
            && pred(&s)
        {
            return Some(s);
        }
        if Instant::now() >= deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
