//! The processes of a run: their names, how each is spoken of, and the order they stop in.

use std::fmt;
use std::time::Duration;

/// One process the supervisor runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ProcessRole {
    /// The replay, which owns the store.
    Replay,
    /// The SAC learner.
    Learner,
    /// The bridge: the import next to the replay, or the export on a collector machine.
    Bridge,
    /// Collector process `i` (0-based on this machine).
    Collector(u32),
}

impl ProcessRole {
    /// The file-name stem of its log and pid files (`replay`, `collector-2`, …).
    pub fn file_name(self) -> String {
        match self {
            Self::Replay => "replay".into(),
            Self::Learner => "learner".into(),
            Self::Bridge => "bridge".into(),
            Self::Collector(i) => format!("collector-{i}"),
        }
    }

    /// How long it gets to stop after SIGTERM before it is killed: the learner writes a
    /// checkpoint and the replay commits what it holds.
    pub fn grace(self) -> Duration {
        Duration::from_secs(match self {
            Self::Collector(_) | Self::Bridge => 10,
            Self::Learner => 60,
            Self::Replay => 30,
        })
    }

    /// Its place in the shutdown: the collectors first (nothing new comes in), then the
    /// learner (which checkpoints), the bridge, and the replay last (which commits what its
    /// collectors sent).
    pub fn stop_rank(self) -> u8 {
        match self {
            Self::Collector(_) => 0,
            Self::Learner => 1,
            Self::Bridge => 2,
            Self::Replay => 3,
        }
    }

    /// What a restart does, said after "restarting it".
    pub fn restart_note(self) -> &'static str {
        match self {
            Self::Replay => ": it recovers every committed unroll",
            Self::Learner => " from its newest checkpoint",
            Self::Bridge | Self::Collector(_) => "",
        }
    }
}

impl fmt::Display for ProcessRole {
    /// "the replay", "collector 2", …, as the launch log speaks of it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Replay => f.write_str("the replay"),
            Self::Learner => f.write_str("the learner"),
            Self::Bridge => f.write_str("the bridge"),
            Self::Collector(i) => write!(f, "collector {i}"),
        }
    }
}

/// `roles` in the order they are stopped (see [`ProcessRole::stop_rank`]); collectors keep
/// their own order.
pub fn shutdown_order(roles: impl IntoIterator<Item = ProcessRole>) -> Vec<ProcessRole> {
    let mut roles: Vec<ProcessRole> = roles.into_iter().collect();
    roles.sort_by_key(|r| r.stop_rank());
    roles
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shutdown_stops_collectors_then_learner_then_bridge_then_replay() {
        // In the order they are started.
        let started = [
            ProcessRole::Replay,
            ProcessRole::Bridge,
            ProcessRole::Learner,
            ProcessRole::Collector(0),
            ProcessRole::Collector(1),
            ProcessRole::Collector(2),
        ];
        assert_eq!(
            shutdown_order(started),
            [
                ProcessRole::Collector(0),
                ProcessRole::Collector(1),
                ProcessRole::Collector(2),
                ProcessRole::Learner,
                ProcessRole::Bridge,
                ProcessRole::Replay,
            ]
        );
        // A collector machine: collectors, then the export.
        assert_eq!(
            shutdown_order([ProcessRole::Bridge, ProcessRole::Collector(0)]),
            [ProcessRole::Collector(0), ProcessRole::Bridge]
        );
    }

    #[test]
    fn the_learner_has_the_longest_grace_to_checkpoint() {
        let graces: Vec<_> = [
            ProcessRole::Collector(0),
            ProcessRole::Bridge,
            ProcessRole::Replay,
        ]
        .iter()
        .map(|r| r.grace())
        .collect();
        assert!(graces.iter().all(|g| *g < ProcessRole::Learner.grace()));
        assert_eq!(ProcessRole::Replay.grace(), Duration::from_secs(30));
        assert_eq!(ProcessRole::Collector(3).grace(), Duration::from_secs(10));
    }

    #[test]
    fn names_are_the_run_directory_stems_and_the_logs_words() {
        assert_eq!(ProcessRole::Collector(7).file_name(), "collector-7");
        assert_eq!(ProcessRole::Collector(7).to_string(), "collector 7");
        assert_eq!(ProcessRole::Replay.to_string(), "the replay");
        assert_eq!(ProcessRole::Learner.file_name(), "learner");
    }
}
