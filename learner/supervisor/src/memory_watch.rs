//! The soak's leak check of one watched process name (`replay`, `learner`, `collector-0`):
//! each process that has held the name is judged between a baseline sample and its last one.

use serde::Serialize;

use crate::ProcessMemory;

/// How old a process must be for its baseline sample, and how long after the baseline its
/// last sample must be for it to be judged, in seconds.
pub const JUDGED_SPAN_S: u64 = 60;

/// One process judged: its memory at the baseline and at its last sample.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct JudgedProcess {
    /// The watched name.
    pub process: String,
    /// Its pid.
    pub pid: u32,
    /// Soak time of the baseline sample, in seconds.
    pub from_s: u64,
    /// Soak time of the last sample, in seconds.
    pub to_s: u64,
    /// Resident memory at both, in KiB.
    pub rss_kib: [u64; 2],
    /// Anonymous memory at both, in KiB.
    pub anon_kib: [u64; 2],
    /// Whether the growth between them counts as a leak ([`ProcessMemory::leaked_to`]).
    pub leaked: bool,
}

#[derive(Debug, Clone)]
struct Instance {
    pid: u32,
    born_s: u64,
    base: Option<(u64, ProcessMemory)>,
    last: Option<(u64, ProcessMemory)>,
}

/// The samples of every process that held one name, and the verdicts on them.
#[derive(Debug, Clone)]
pub struct MemoryWatch {
    name: String,
    from_s: u64,
    current: Option<Instance>,
    judged: Vec<JudgedProcess>,
}

impl MemoryWatch {
    /// Watches `name`, taking baselines at soak time `from_s` or later.
    pub fn new(name: impl Into<String>, from_s: u64) -> Self {
        Self {
            name: name.into(),
            from_s,
            current: None,
            judged: Vec::new(),
        }
    }

    /// Takes the sample at soak time `t_s` of the process that holds the name now (`pid`, with
    /// its `memory`; either `None` when there is none). A new pid closes the record of the
    /// one before: it is judged if it was sampled long enough.
    pub fn sample(&mut self, t_s: u64, pid: Option<u32>, memory: Option<ProcessMemory>) {
        let Some(pid) = pid else { return };
        if self.current.as_ref().is_none_or(|c| c.pid != pid) {
            self.finish();
            self.current = Some(Instance {
                pid,
                born_s: t_s,
                base: None,
                last: None,
            });
        }
        let (Some(current), Some(memory)) = (self.current.as_mut(), memory) else {
            return;
        };
        if memory.anon_kib == 0 {
            return;
        }
        if current.base.is_none()
            && t_s >= self.from_s
            && t_s.saturating_sub(current.born_s) >= JUDGED_SPAN_S
        {
            current.base = Some((t_s, memory));
        }
        if current.base.is_some() {
            current.last = Some((t_s, memory));
        }
    }

    /// Closes the record of the current process, judging it if its baseline and last sample
    /// are [`JUDGED_SPAN_S`] apart or more.
    pub fn finish(&mut self) {
        let Some(instance) = self.current.take() else {
            return;
        };
        let (Some((from_s, base)), Some((to_s, last))) = (instance.base, instance.last) else {
            return;
        };
        if to_s - from_s < JUDGED_SPAN_S {
            return;
        }
        self.judged.push(JudgedProcess {
            process: self.name.clone(),
            pid: instance.pid,
            from_s,
            to_s,
            rss_kib: [base.rss_kib, last.rss_kib],
            anon_kib: [base.anon_kib, last.anon_kib],
            leaked: base.leaked_to(last),
        });
    }

    /// The processes judged so far.
    pub fn judged(&self) -> &[JudgedProcess] {
        &self.judged
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rss_kib: u64, anon_kib: u64) -> Option<ProcessMemory> {
        Some(ProcessMemory { rss_kib, anon_kib })
    }

    #[test]
    fn a_process_is_judged_from_its_first_sample_after_the_baseline_time_and_a_minute_of_age() {
        let mut watch = MemoryWatch::new("collector-0", 30);
        for t in (0..=200).step_by(5) {
            // Born at 0 s; grows until 100 s, then stays.
            let rss = 1000 + 10 * t.min(100);
            watch.sample(t, Some(42), m(rss, 500));
        }
        watch.finish();
        let judged = watch.judged();
        assert_eq!(judged.len(), 1);
        // Baseline at 60 s (a minute old, and past 30 s), last at 200 s.
        assert_eq!((judged[0].from_s, judged[0].to_s), (60, 200));
        assert_eq!(judged[0].rss_kib, [1600, 2000]);
        assert!(judged[0].leaked, "1600 to 2000 KiB is 25 %");
    }

    #[test]
    fn a_process_replaced_too_soon_is_not_judged_and_its_successor_is() {
        let mut watch = MemoryWatch::new("replay", 0);
        // The first replay lives 100 s: baseline at 60 s, last at 95 s: not judged.
        for t in (0..100).step_by(5) {
            watch.sample(t, Some(1), m(5000, 2800));
        }
        // The second, from 100 s to 250 s, stays flat: judged, no leak.
        for t in (100..=250).step_by(5) {
            watch.sample(t, Some(2), m(5000, 2800));
        }
        // No process for a while (between a kill and its restart) changes nothing.
        watch.sample(255, None, None);
        watch.finish();
        let judged = watch.judged();
        assert_eq!(judged.len(), 1);
        assert_eq!(judged[0].pid, 2);
        assert_eq!((judged[0].from_s, judged[0].to_s), (160, 250));
        assert!(!judged[0].leaked);
    }

    #[test]
    fn samples_without_anonymous_memory_are_skipped() {
        let mut watch = MemoryWatch::new("learner", 0);
        watch.sample(0, Some(7), m(100, 100));
        watch.sample(60, Some(7), m(0, 0));
        watch.sample(130, Some(7), m(100, 0));
        watch.finish();
        assert!(watch.judged().is_empty());
    }
}
