//! The replay's status: its ingest counters and the snapshot written to the run's status files.

use std::borrow::Cow;
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Episodes the recent return and success rate are taken over.
pub(crate) const RECENT_EPISODES: usize = 100;

/// Counters of the ingest loop, written to the status file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct IngestCounters {
    /// Frames validated and stored.
    pub frames: u64,
    /// Bytes of those frames (header + body).
    pub bytes: u64,
    /// Unrolls committed by this process.
    pub unrolls: u64,
    /// Frames dropped as invalid.
    pub invalid: u64,
    /// Invalid frames by reason.
    pub invalid_by_reason: BTreeMap<Cow<'static, str>, u64>,
    /// Valid frames not stored because the store holds their step already: a collector's
    /// frame at or before the last step stored from it (a resend).
    #[serde(default)]
    pub duplicates: u64,
    /// Collectors connected now.
    pub collectors: usize,
    /// Collector streams that ended (publisher gone).
    pub collectors_gone: u64,
    /// Wall-clock time of the first stored frame, ns since the Unix epoch (0: none yet).
    pub first_frame_unix_ns: u64,
    /// Wall-clock time of the latest stored frame, ns since the Unix epoch.
    pub last_frame_unix_ns: u64,
    /// Episodes seen to their end (terminal or truncated) from their first step.
    pub episodes: u64,
    /// Mean return of the last 100 such episodes (0 before any).
    pub recent_mean_return: f64,
    /// Fraction of them that ended in success.
    pub recent_success_rate: f64,
}

/// A snapshot of the replay for the status file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayStatus {
    /// "running" or "stopped".
    pub state: Cow<'static, str>,
    /// Process id.
    pub pid: u32,
    /// Seconds since start.
    pub uptime_s: f64,
    /// Ingest counters.
    #[serde(flatten)]
    pub counters: IngestCounters,
    /// Frames per second over the last status period.
    pub frames_per_s: f64,
    /// GB/s over the last status period.
    pub gbps: f64,
    /// Unrolls readable now.
    pub live_unrolls: u64,
    /// Frames readable now.
    pub live_frames: u64,
    /// Frame slots over all shards.
    pub total_slots: u64,
    /// `live_frames / total_slots`.
    pub fill: f64,
    /// Unrolls evicted over the store's life.
    pub evicted_unrolls: u64,
    /// What recovery found at start.
    pub recovered_unrolls: u64,
    /// Records discarded by recovery.
    pub discarded_on_recovery: u64,
    /// Connected collectors: (id, frames stored, frames dropped as invalid).
    pub streams: Vec<(u32, u64, u64)>,
}

impl ReplayStatus {
    /// The status as one line, as the launcher prints it every second.
    pub fn line(&self) -> String {
        format!(
            "{:.0} frames/s ({:.2} GB/s) | frames {} | unrolls {} live {} | fill {:.1}% | evicted {} | invalid {} | collectors {} | episodes {} return {:.2} success {:.0}%",
            self.frames_per_s,
            self.gbps,
            self.counters.frames,
            self.counters.unrolls,
            self.live_unrolls,
            self.fill * 100.0,
            self.evicted_unrolls,
            self.counters.invalid,
            self.counters.collectors,
            self.counters.episodes,
            self.counters.recent_mean_return,
            self.counters.recent_success_rate * 100.0
        )
    }
}
