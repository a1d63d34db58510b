//! The `[collector]` table: synthetic episodes and how long a send may wait.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, field_err};

/// The `[collector]` table; [`CollectorConfig::check`] holds each field's range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CollectorConfig {
    /// Shortest synthetic episode, steps (default 5).
    pub episode_len_min: u32,
    /// Longest synthetic episode, steps (default 250).
    pub episode_len_max: u32,
    /// How long a send may wait for a full replay queue before the replay is presumed dead
    /// and the collector reconnects, ms (default 2000).
    pub send_timeout_ms: u64,
}

impl Default for CollectorConfig {
    fn default() -> Self {
        Self {
            episode_len_min: 5,
            episode_len_max: 250,
            send_timeout_ms: 2000,
        }
    }
}

impl CollectorConfig {
    /// The bounded wait on a full replay queue.
    pub fn send_timeout(&self) -> Duration {
        Duration::from_millis(self.send_timeout_ms)
    }

    /// Checks every field against its range; the error names the first that is out of it.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.episode_len_min == 0 || self.episode_len_min > self.episode_len_max {
            return Err(field_err(
                "collector.episode_len_min",
                self.episode_len_min,
                format!(
                    "must be within 1..=collector.episode_len_max ({})",
                    self.episode_len_max
                ),
            ));
        }
        if self.send_timeout_ms == 0 {
            return Err(field_err(
                "collector.send_timeout_ms",
                0,
                "must be positive",
            ));
        }
        Ok(())
    }
}
