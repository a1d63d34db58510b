//! What each bridge reports every status period (written as JSON into its run directory).

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::registry::ExportEntry;

/// The export's status (`bridge-export-status.json` of the collector machine's run).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExportStatus {
    /// `waiting` (for the import to admit it), `running` or `stopped`.
    pub state: Cow<'static, str>,
    /// Process id.
    pub pid: u32,
    /// Seconds since start.
    pub uptime_s: f64,
    /// The ids it carries.
    pub ids: String,
    /// Whether a zenoh session with the import is up now.
    pub connected: bool,
    /// Frames passed to zenoh.
    pub frames: u64,
    /// Their bytes.
    pub bytes: u64,
    /// Frames per second over the last status period.
    pub frames_per_s: f64,
    /// GB/s over the last status period.
    pub gbps: f64,
    /// Local collectors whose frames it carries.
    pub collectors: Vec<u32>,
    /// Local collectors it does not carry: their ids are outside its range.
    pub outside_range: Vec<u32>,
    /// Version of the newest weights passed to the local collectors.
    pub weights_version: Option<u64>,
    /// Weights blobs passed on.
    pub weights_forwarded: u64,
    /// Weights blobs that arrived damaged and were not passed on.
    pub weights_refused: u64,
}

/// The import's status (`bridge-import-status.json` of the replay's run).
#[derive(Debug, Clone, Default, Serialize)]
pub struct ImportStatus {
    /// `running` or `stopped`.
    pub state: &'static str,
    /// Process id.
    pub pid: u32,
    /// Seconds since start.
    pub uptime_s: f64,
    /// Frames published into the replay's services.
    pub frames: u64,
    /// Their bytes.
    pub bytes: u64,
    /// Frames per second over the last status period.
    pub frames_per_s: f64,
    /// GB/s over the last status period.
    pub gbps: f64,
    /// Admitted exports.
    pub exports: Vec<ExportEntry>,
    /// Registrations refused.
    pub registrations_refused: u64,
    /// Frames not passed on, by reason (`length`, `key`, `unregistered`).
    pub refused: BTreeMap<&'static str, u64>,
    /// Collector ids it publishes for now.
    pub collectors: Vec<u32>,
    /// Version of the newest weights it serves.
    pub weights_version: Option<u64>,
    /// Weights blobs sent to exports.
    pub weights_served: u64,
}

impl ExportStatus {
    /// The status as one line, as the launcher of a collector machine prints it every second.
    pub fn line(&self) -> String {
        let weights = self
            .weights_version
            .map_or_else(|| "none".to_string(), |v| v.to_string());
        format!(
            "export {}: {} frames, {:.0} frames/s, import connected {}, weights {weights}",
            self.state, self.frames, self.frames_per_s, self.connected
        )
    }
}

/// Writes `value` as JSON to `path`, replaced whole (readers never see half a file). Best
/// effort: a status that cannot be written is retried next period.
pub fn write_status(path: &Path, value: &impl Serialize) {
    if let Ok(json) = serde_json::to_vec(value) {
        let _ = sacnav_shared::write_atomic(path, &json);
    }
}
