//! How many times the launcher restarted each kind of process, readable while it runs.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::ProcessRole;

/// Restarts so far, by kind of process (every collector counted together). The launcher
/// updates it; others read it through the `Arc` that [`crate::Launcher::restart_counts`]
/// hands out.
#[derive(Debug, Default)]
pub struct RestartCounts {
    replay: AtomicU64,
    learner: AtomicU64,
    bridge: AtomicU64,
    collectors: AtomicU64,
}

impl RestartCounts {
    fn counter(&self, role: ProcessRole) -> &AtomicU64 {
        match role {
            ProcessRole::Replay => &self.replay,
            ProcessRole::Learner => &self.learner,
            ProcessRole::Bridge => &self.bridge,
            ProcessRole::Collector(_) => &self.collectors,
        }
    }

    /// Counts one restart of `role`.
    pub fn record(&self, role: ProcessRole) {
        self.counter(role).fetch_add(1, Ordering::Relaxed);
    }

    /// Restarts of `role` (of any collector, for a collector).
    pub fn of(&self, role: ProcessRole) -> u64 {
        self.counter(role).load(Ordering::Relaxed)
    }

    /// Restarts of every process.
    pub fn total(&self) -> u64 {
        [
            ProcessRole::Replay,
            ProcessRole::Learner,
            ProcessRole::Bridge,
            ProcessRole::Collector(0),
        ]
        .into_iter()
        .map(|role| self.of(role))
        .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restarts_are_counted_by_kind_and_in_all() {
        let counts = RestartCounts::default();
        counts.record(ProcessRole::Collector(0));
        counts.record(ProcessRole::Collector(3));
        counts.record(ProcessRole::Replay);
        assert_eq!(counts.of(ProcessRole::Collector(1)), 2);
        assert_eq!(counts.of(ProcessRole::Replay), 1);
        assert_eq!(counts.of(ProcessRole::Learner), 0);
        assert_eq!(counts.total(), 3);
    }
}
