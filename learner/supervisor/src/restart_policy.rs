//! When a process that died is started again, and when the run stops instead.

use std::time::Duration;

use crate::Exit;

/// What to do about a process that died.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Start it again.
    Restart,
    /// It keeps dying at start-up: stop the run.
    CrashLoop,
}

/// The crash-loop rule: a process that dies within `quick` of its start `limit` times in a
/// row is crash-looping. A kill from outside (SIGKILL, SIGTERM) is not a crash and, like a
/// death after a longer life, starts the count again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RestartPolicy {
    /// A death this soon after the start counts as quick.
    pub quick: Duration,
    /// Quick deaths in a row that stop the run.
    pub limit: u32,
}

impl Default for RestartPolicy {
    /// 5 deaths in a row, each within 5 s of the start.
    fn default() -> Self {
        Self {
            quick: Duration::from_secs(5),
            limit: 5,
        }
    }
}

impl RestartPolicy {
    /// Counts a death after `lived` that ended as `exit` into `quick_deaths` (the process's
    /// count of quick deaths in a row) and says what to do.
    pub fn on_death(&self, quick_deaths: &mut u32, exit: Exit, lived: Duration) -> Verdict {
        if exit.is_outside_kill() || lived >= self.quick {
            *quick_deaths = 0;
        } else {
            *quick_deaths += 1;
        }
        if *quick_deaths >= self.limit {
            Verdict::CrashLoop
        } else {
            Verdict::Restart
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOON: Duration = Duration::from_secs(1);
    const LATE: Duration = Duration::from_secs(6);

    #[test]
    fn five_quick_crashes_in_a_row_are_a_crash_loop() {
        let policy = RestartPolicy::default();
        let mut count = 0;
        for _ in 0..4 {
            assert_eq!(
                policy.on_death(&mut count, Exit::Code(1), SOON),
                Verdict::Restart
            );
        }
        assert_eq!(
            policy.on_death(&mut count, Exit::Code(1), SOON),
            Verdict::CrashLoop
        );
    }

    #[test]
    fn a_long_life_or_a_kill_from_outside_starts_the_count_again() {
        let policy = RestartPolicy::default();
        let mut count = 0;
        for _ in 0..4 {
            policy.on_death(&mut count, Exit::Signal(11), SOON);
        }
        assert_eq!(count, 4);
        // Lived past 5 s: not quick.
        assert_eq!(
            policy.on_death(&mut count, Exit::Code(1), LATE),
            Verdict::Restart
        );
        assert_eq!(count, 0);
        for _ in 0..4 {
            policy.on_death(&mut count, Exit::Code(101), SOON);
        }
        // SIGKILL from outside within a second of the start is still no crash.
        for outside in [Exit::Signal(9), Exit::Signal(15), Exit::Code(137)] {
            assert_eq!(policy.on_death(&mut count, outside, SOON), Verdict::Restart);
            assert_eq!(count, 0);
        }
    }

    #[test]
    fn exactly_the_limit_counts_as_quick_at_the_boundary() {
        let policy = RestartPolicy {
            quick: Duration::from_secs(5),
            limit: 2,
        };
        let mut count = 0;
        assert_eq!(
            policy.on_death(&mut count, Exit::Code(1), Duration::from_millis(4999)),
            Verdict::Restart
        );
        // 5 s is no longer "within 5 s".
        assert_eq!(
            policy.on_death(&mut count, Exit::Code(1), Duration::from_secs(5)),
            Verdict::Restart
        );
        assert_eq!(count, 0);
        policy.on_death(&mut count, Exit::Code(1), SOON);
        assert_eq!(
            policy.on_death(&mut count, Exit::Code(1), SOON),
            Verdict::CrashLoop
        );
    }
}
