//! When the soak kills what: a collector every few seconds, the replay every few minutes (the
//! first after half the period), the learner every few minutes once it has checkpointed since
//! its start; nothing in the last stretch, so that the run checked at the end has settled.

/// What the soak kills.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Victim {
    /// A collector other than collector 0.
    Collector,
    /// The replay.
    Replay,
    /// The learner.
    Learner,
}

/// The soak's kill times, in whole seconds of soak time.
#[derive(Debug, Clone)]
pub struct KillSchedule {
    total_s: u64,
    settle_s: u64,
    every: [u64; 3],
    next: [u64; 3],
}

impl KillSchedule {
    /// Kills over a soak of `total_s` seconds, every `collector_s`, `replay_s` and `learner_s`
    /// seconds (each at least 1); the last tenth of the soak, at most a minute, has none.
    pub fn new(total_s: u64, collector_s: u64, replay_s: u64, learner_s: u64) -> Self {
        let every = [collector_s.max(1), replay_s.max(1), learner_s.max(1)];
        Self {
            total_s,
            settle_s: (total_s / 10).min(60),
            every,
            next: [every[0], every[1] / 2, every[2]],
        }
    }

    /// The seconds at the end without kills.
    pub fn settle_s(&self) -> u64 {
        self.settle_s
    }

    /// The kills due at soak time `t_s`; the learner's only when `learner_ready` says so (it
    /// has written a checkpoint since it started; asked only when its kill is due), else it
    /// stays due. Each kill returned schedules the next of its kind a period later.
    pub fn due(&mut self, t_s: u64, learner_ready: impl FnOnce() -> bool) -> Vec<Victim> {
        if t_s >= self.total_s.saturating_sub(self.settle_s) {
            return Vec::new();
        }
        let mut due = Vec::new();
        for (i, victim) in [Victim::Collector, Victim::Replay].into_iter().enumerate() {
            if t_s >= self.next[i] {
                due.push(victim);
                self.next[i] = t_s + self.every[i];
            }
        }
        if t_s >= self.next[2] && learner_ready() {
            due.push(Victim::Learner);
            self.next[2] = t_s + self.every[2];
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kills(
        schedule: &mut KillSchedule,
        total_s: u64,
        ready: impl Fn(u64) -> bool,
    ) -> Vec<(u64, Victim)> {
        (1..total_s)
            .flat_map(|t| {
                schedule
                    .due(t, || ready(t))
                    .into_iter()
                    .map(move |v| (t, v))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn kills_come_at_their_periods_and_stop_before_the_end() {
        // 20 minutes: collectors every 8 s, the replay at 120 s then every 240 s, the learner
        // every 240 s; none in the last 60 s.
        let mut schedule = KillSchedule::new(1200, 8, 240, 240);
        assert_eq!(schedule.settle_s(), 60);
        let all = kills(&mut schedule, 1200, |_| true);
        let at = |victim| -> Vec<u64> {
            all.iter()
                .filter(|(_, v)| *v == victim)
                .map(|(t, _)| *t)
                .collect()
        };
        assert_eq!(at(Victim::Replay), [120, 360, 600, 840, 1080]);
        assert_eq!(at(Victim::Learner), [240, 480, 720, 960]);
        let collectors = at(Victim::Collector);
        assert_eq!(collectors.first(), Some(&8));
        assert_eq!(collectors.len(), 142);
        assert!(collectors.iter().all(|&t| t < 1140));
    }

    #[test]
    fn a_learner_kill_waits_for_a_checkpoint_since_its_start() {
        let mut schedule = KillSchedule::new(600, 1000, 2000, 100);
        // Not ready until 130 s; then ready again only from 300 s.
        let all = kills(&mut schedule, 600, |t| (130..140).contains(&t) || t >= 300);
        let learner: Vec<u64> = all.iter().map(|(t, _)| *t).collect();
        assert_eq!(learner, [130, 300, 400, 500]);
        // A short soak settles for a tenth of it.
        assert_eq!(KillSchedule::new(150, 5, 40, 40).settle_s(), 15);
    }
}
