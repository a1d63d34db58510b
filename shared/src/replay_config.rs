//! The `[replay]` table: where and how large the store is, how the replay meets collectors.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::config::MAX_UNROLL_LIMIT;
use crate::config_error::{ConfigError, field_err};

/// Where the replay keeps its shard files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StorageKind {
    /// On `/dev/shm` (tmpfs, RAM): survives any process crash, not a reboot; no page-fault or
    /// writeback cost. The run directory gets a `shards` symlink to it.
    Shm,
    /// In `<run dir>/shards` on whatever file system holds the run directory.
    Dir,
}

/// The `[replay]` table; [`ReplayConfig::check`] holds each field's range (the capacity is
/// checked against the frame layout by [`Config`](crate::Config)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayConfig {
    /// Shard location (default `"shm"`).
    pub storage: StorageKind,
    /// Total size of all shard files in MiB (default 1024).
    pub capacity_mib: u64,
    /// Number of shard files (default 4).
    pub shard_count: u32,
    /// Longest unroll in steps (default 100, at most 116).
    pub max_unroll: u32,
    /// Most collectors connected at once (default 64).
    pub max_collectors: u32,
    /// Frames each collector may have queued towards the replay (default 32).
    pub subscriber_buffer: u32,
    /// Period of the status file and of collector discovery, ms (default 250).
    pub status_interval_ms: u64,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        Self {
            storage: StorageKind::Shm,
            capacity_mib: 1024,
            shard_count: 4,
            max_unroll: 100,
            max_collectors: 64,
            subscriber_buffer: 32,
            status_interval_ms: 250,
        }
    }
}

impl ReplayConfig {
    /// Frame slots per shard file that `capacity_mib` holds for frames of `frame_bytes`.
    pub fn slots_per_shard(&self, frame_bytes: usize) -> u64 {
        self.capacity_mib.saturating_mul(1 << 20)
            / (frame_bytes as u64).max(1)
            / u64::from(self.shard_count.max(1))
    }

    /// The status and discovery period.
    pub fn status_interval(&self) -> Duration {
        Duration::from_millis(self.status_interval_ms)
    }

    /// Checks every field against its range; the error names the first that is out of it.
    pub fn check(&self) -> Result<(), ConfigError> {
        let r = self;
        if r.shard_count == 0 || r.shard_count > 4096 {
            return Err(field_err(
                "replay.shard_count",
                r.shard_count,
                "must be within 1..=4096",
            ));
        }
        if r.max_unroll == 0 || r.max_unroll > MAX_UNROLL_LIMIT {
            return Err(field_err(
                "replay.max_unroll",
                r.max_unroll,
                format!("must be within 1..={MAX_UNROLL_LIMIT}"),
            ));
        }
        if r.max_collectors == 0 || r.max_collectors > 4096 {
            return Err(field_err(
                "replay.max_collectors",
                r.max_collectors,
                "must be within 1..=4096",
            ));
        }
        if r.subscriber_buffer == 0 || r.subscriber_buffer > 4096 {
            return Err(field_err(
                "replay.subscriber_buffer",
                r.subscriber_buffer,
                "must be within 1..=4096",
            ));
        }
        if r.status_interval_ms == 0 || r.status_interval_ms > 60_000 {
            return Err(field_err(
                "replay.status_interval_ms",
                r.status_interval_ms,
                "must be within 1..=60000",
            ));
        }
        Ok(())
    }
}
