//! What a soak found: its figures and checks, as `DIR/soak.json` holds them.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::{JudgedProcess, ProcessMemory};

/// Kills of each kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Kills {
    /// Collectors (other than collector 0) killed.
    pub collector: u64,
    /// Replay kills.
    pub replay: u64,
    /// Learner kills.
    pub learner: u64,
}

/// One watched process name's memory at the baseline time and at the end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct MemoryAtBothEnds {
    /// Resident memory at both, in KiB (0: no process then).
    pub rss_kib: [u64; 2],
    /// Anonymous memory at both, in KiB.
    pub anon_kib: [u64; 2],
}

impl MemoryAtBothEnds {
    /// From the samples at the baseline time and at the end.
    pub fn of(start: ProcessMemory, end: ProcessMemory) -> Self {
        Self {
            rss_kib: [start.rss_kib, end.rss_kib],
            anon_kib: [start.anon_kib, end.anon_kib],
        }
    }
}

/// A soak's result (`DIR/soak.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoakReport {
    /// Its length in minutes.
    pub minutes: f64,
    /// Kills of each kind.
    pub kills: Kills,
    /// Restarts the launcher made, of every process.
    pub restarts: u64,
    /// Restarts of the replay.
    pub replay_restarts: u64,
    /// The update counts the learner resumed from, in order.
    pub learner_resumes: Vec<u64>,
    /// The learner's updates at the end (its last metrics line).
    pub learner_updates: u64,
    /// Frames in the store at the end (`verify`).
    pub frames: u64,
    /// Frames `verify` found bad (`None`: it could not run).
    pub bad_frames: Option<u64>,
    /// The soak time of the first memory figures, in seconds.
    pub memory_from_s: u64,
    /// Memory of each watched name at `memory_from_s` and at the end.
    pub memory: BTreeMap<String, MemoryAtBothEnds>,
    /// Every watched process sampled long enough to be judged.
    pub processes_judged: Vec<JudgedProcess>,
    /// Each check and whether it passed.
    pub checks: BTreeMap<&'static str, bool>,
    /// Why the soak ended before its time, if it did.
    pub stopped_early: Option<String>,
    /// Whether every check passed.
    pub passed: bool,
}

impl SoakReport {
    /// Records check `name`; `passed` is then the conjunction of all of them.
    pub fn check(&mut self, name: &'static str, ok: bool) {
        self.checks.insert(name, ok);
        self.passed = self.checks.values().all(|&ok| ok);
    }

    /// The checks that failed.
    pub fn failures(&self) -> Vec<&'static str> {
        self.checks
            .iter()
            .filter(|(_, ok)| !**ok)
            .map(|(name, _)| *name)
            .collect()
    }
}

/// Whether the learner resumed after each of its `kills`, each time from at least as many
/// updates as the time before, and ended (`final_updates`) past its last resume.
pub fn learner_resumed_and_grew(resumes: &[u64], kills: u64, final_updates: u64) -> bool {
    let ordered = resumes.windows(2).all(|w| w[1] >= w[0]);
    let last = resumes.last().copied().unwrap_or(0);
    ordered && resumes.len() as u64 >= kills && final_updates > last
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resumes_must_follow_every_kill_never_go_back_and_be_passed() {
        assert!(learner_resumed_and_grew(&[500, 1000, 1000, 2000], 4, 2880));
        assert!(
            !learner_resumed_and_grew(&[500, 1000], 3, 2880),
            "a kill without a resume"
        );
        assert!(
            !learner_resumed_and_grew(&[1000, 500], 2, 2880),
            "a resume went back"
        );
        assert!(
            !learner_resumed_and_grew(&[500, 2000], 2, 2000),
            "no update after the last"
        );
        assert!(
            learner_resumed_and_grew(&[], 0, 1),
            "no kill: it only has to have updated"
        );
        assert!(!learner_resumed_and_grew(&[], 0, 0));
    }

    #[test]
    fn the_report_passes_only_when_every_check_does() {
        let mut report = SoakReport {
            minutes: 1.0,
            kills: Kills::default(),
            restarts: 0,
            replay_restarts: 0,
            learner_resumes: Vec::new(),
            learner_updates: 0,
            frames: 0,
            bad_frames: None,
            memory_from_s: 0,
            memory: BTreeMap::new(),
            processes_judged: Vec::new(),
            checks: BTreeMap::new(),
            stopped_early: None,
            passed: false,
        };
        report.check("verify_clean", true);
        assert!(report.passed);
        report.check("ran_to_the_end", false);
        report.check("launcher_succeeded", true);
        assert!(!report.passed);
        assert_eq!(report.failures(), ["ran_to_the_end"]);
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["checks"]["ran_to_the_end"], false);
        assert_eq!(json["passed"], false);
    }
}
