//! SAC updates of the learner's presets, timed by `sacnav-learner bench`.

use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use anyhow::Context;

use super::report::LearnerFigures;
use crate::{Proc, bin};

/// Times `updates` updates of `preset` (B × T = `batch` × `crop_len`) on crops of the store
/// of `dir`, on the best device there is.
pub fn learner_bench(
    dir: &Path,
    preset: &str,
    updates: usize,
    batch: usize,
    crop_len: usize,
) -> anyhow::Result<LearnerFigures> {
    let mut cmd = Process::new(bin("sacnav-learner"));
    cmd.args(["bench", "--preset", preset, "--device", "auto", "--updates"])
        .arg(updates.to_string())
        .arg("--batch")
        .arg(batch.to_string())
        .arg("--crop-len")
        .arg(crop_len.to_string())
        .arg("--dir")
        .arg(dir);
    let out = Proc::spawn(&format!("learner bench ({preset})"), &mut cmd)?
        .wait_success(Duration::from_secs(600))?;
    last_json(&out, "learner bench")
}

/// The last line of `out` that is a JSON object, read as `T`: what a child of the bench
/// (`who`) printed as its figures after its own log lines.
pub fn last_json<T: serde::de::DeserializeOwned>(out: &str, who: &str) -> anyhow::Result<T> {
    let line = out
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .with_context(|| format!("{who} printed no JSON"))?;
    serde_json::from_str(line).with_context(|| format!("{who} printed {line}"))
}
