//! When a training run samples its progress and starts a held-out evaluation.

use std::time::Duration;

/// How often the progress is sampled.
pub const SAMPLE_EVERY: Duration = Duration::from_secs(10);

/// The schedule of a training run's report steps: a progress sample every
/// [`SAMPLE_EVERY`] once the replay reports, and a held-out evaluation every `total / evals`
/// (at least a second) whenever the previous one has finished.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EvalSchedule {
    interval: Duration,
    next_eval: Duration,
    next_sample: Duration,
}

impl EvalSchedule {
    /// `evals` evaluations spread over `total`.
    pub fn new(total: Duration, evals: u32) -> Self {
        let interval = Duration::from_secs((total.as_secs() / u64::from(evals.max(1))).max(1));
        Self {
            interval,
            next_eval: interval,
            next_sample: Duration::ZERO,
        }
    }

    /// The time between evaluations.
    pub fn interval(&self) -> Duration {
        self.interval
    }

    /// Whether to sample the progress at `t` (the replay has reported when `ready`); a
    /// sample moves the next one [`SAMPLE_EVERY`] on.
    pub fn sample_due(&mut self, t: Duration, ready: bool) -> bool {
        if ready && t >= self.next_sample {
            self.next_sample = t + SAMPLE_EVERY;
            true
        } else {
            false
        }
    }

    /// Whether an evaluation is due at `t` while none runs (`idle`); the slot is used up
    /// either way (with no new checkpoint, none is started until the next one).
    pub fn eval_due(&mut self, t: Duration, idle: bool) -> bool {
        if idle && t >= self.next_eval {
            self.next_eval += self.interval;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn secs(s: u64) -> Duration {
        Duration::from_secs(s)
    }

    #[test]
    fn evaluations_are_evenly_spaced_and_wait_for_the_running_one() {
        let mut s = EvalSchedule::new(secs(40), 3);
        assert_eq!(s.interval(), secs(13));
        let due: Vec<u64> = (0..=40).filter(|&t| s.eval_due(secs(t), true)).collect();
        assert_eq!(due, [13, 26, 39]);
        // One still running at 26 s holds the next start back until it ends.
        let mut s = EvalSchedule::new(secs(40), 3);
        let due: Vec<u64> = (0..=40)
            .filter(|&t| s.eval_due(secs(t), !(20..30).contains(&t)))
            .collect();
        assert_eq!(due, [13, 30, 39]);
        // More evaluations than seconds: one a second.
        assert_eq!(EvalSchedule::new(secs(5), 10).interval(), secs(1));
    }

    #[test]
    fn samples_come_every_ten_seconds_once_the_replay_reports() {
        let mut s = EvalSchedule::new(secs(60), 10);
        let due: Vec<u64> = (0..=35)
            .filter(|&t| s.sample_due(secs(t), t >= 3))
            .collect();
        assert_eq!(due, [3, 13, 23, 33]);
    }
}
