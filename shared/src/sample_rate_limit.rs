//! The run's sample-to-insert ratio, held in both directions.

use crate::config::Config;
use crate::learner_config::LearnerConfig;

/// Sampled steps per inserted step held inside a band, as Reverb's `SampleToInsertRatio` does:
/// the learner waits when it has sampled more than the ratio allows, the collectors wait when
/// they have inserted more. Steps stored before training may start (`min_stored_steps`) are
/// not counted, and either side may run `slack` inserted steps ahead.
///
/// With `sampled` and `inserted` the totals so far and `m` = `min_stored`, both sides together
/// keep
///
/// ```text
/// ratio × (inserted − m − slack) ≤ sampled ≤ ratio × (inserted − m + slack)
/// ```
///
/// up to what each side does between two checks (one update; one step of a collector's
/// environments and the steps of its episodes not yet committed). Neither side can wait on the
/// other for ever while `ratio × slack` covers one update ([`Config`] checks it).
///
/// ```
/// use sacnav_shared::{Config, SampleRateLimit};
///
/// let config = Config::from_toml("[learner]\nsample_ratio = 8.0\nsample_ratio_slack = 5000", "example").unwrap();
/// let limit = SampleRateLimit::of(&config).unwrap();
/// // Before training starts, the collectors fill the store up to min_stored + slack.
/// assert!(limit.collector_may_insert(0, 2000 + 4999));
/// assert!(!limit.collector_may_insert(0, 2000 + 5001));
/// // Of the first min_stored steps the learner may sample up to 8 × 5000 steps before more
/// // are inserted.
/// assert!(limit.learner_may_sample(39_000, 640, 2000));
/// assert!(!limit.learner_may_sample(39_500, 640, 2000));
/// // With 1000 more inserted, 8000 more may be sampled.
/// assert!(limit.learner_may_sample(47_000, 640, 3000));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRateLimit {
    /// Sampled steps per inserted step.
    pub ratio: f64,
    /// Inserted steps either side may run ahead of the ratio.
    pub slack: u64,
    /// Steps stored before training starts, not counted against the ratio.
    pub min_stored: u64,
}

impl SampleRateLimit {
    /// The limit `config` asks for (`learner.sample_ratio`, `learner.sample_ratio_slack`,
    /// `learner.min_stored_steps`); `None` when its ratio is 0.
    pub fn of(config: &Config) -> Option<Self> {
        let band = Self::of_learner(&config.learner);
        (band.ratio > 0.0).then_some(band)
    }

    /// The band of `learner` whatever its ratio: [`SampleRateLimit::held`] measures the
    /// ratio of a run that holds none.
    pub fn of_learner(learner: &LearnerConfig) -> Self {
        Self {
            ratio: learner.sample_ratio,
            slack: learner.sample_ratio_slack,
            min_stored: learner.min_stored_steps,
        }
    }

    /// Whether the learner, having sampled `sampled` steps of the `inserted` so far, may
    /// sample `steps` more.
    pub fn learner_may_sample(&self, sampled: u64, steps: u64, inserted: u64) -> bool {
        let counted = inserted.saturating_sub(self.min_stored) + self.slack;
        sampled.saturating_add(steps) as f64 <= self.ratio * counted as f64
    }

    /// Whether the collectors, with `inserted` steps stored so far against the learner's
    /// `sampled`, may insert more.
    pub fn collector_may_insert(&self, sampled: u64, inserted: u64) -> bool {
        let counted = inserted.saturating_sub(self.min_stored);
        counted as f64 <= sampled as f64 / self.ratio + self.slack as f64
    }

    /// The ratio the run has held so far: sampled steps per counted inserted step (0 before
    /// any is counted).
    pub fn held(&self, sampled: u64, inserted: u64) -> f64 {
        let counted = inserted.saturating_sub(self.min_stored);
        if counted == 0 {
            0.0
        } else {
            sampled as f64 / counted as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A learner and one collector taking turns on a clock of ticks: the learner updates every
    /// `learner_every` ticks (`per_update` sampled steps), the collector steps `envs`
    /// environments every `collector_every` ticks and commits them as episodes of `episode`
    /// steps (inserted counts only committed steps, as the store does). Each side asks the
    /// limit first. Returns (sampled, inserted, most steps the collector held back) after each
    /// tick.
    fn run(
        limit: &SampleRateLimit,
        ticks: u64,
        learner_every: u64,
        collector_every: u64,
        (per_update, envs, episode): (u64, u64, u64),
    ) -> Vec<(u64, u64)> {
        let (mut sampled, mut inserted, mut pending) = (0u64, 0u64, 0u64);
        let mut trace = Vec::new();
        for tick in 0..ticks {
            if tick % learner_every == 0
                && inserted >= limit.min_stored
                && limit.learner_may_sample(sampled, per_update, inserted)
            {
                sampled += per_update;
            }
            if tick % collector_every == 0 && limit.collector_may_insert(sampled, inserted) {
                pending += envs;
                if pending >= envs * episode {
                    inserted += pending;
                    pending = 0;
                }
            }
            trace.push((sampled, inserted));
        }
        trace
    }

    /// Every point of `trace` inside the band, widened by one update and one batch of
    /// episodes.
    fn assert_in_band(limit: &SampleRateLimit, trace: &[(u64, u64)], margin: (u64, u64)) {
        let (per_update, batch) = (margin.0 as f64, margin.1);
        for (i, &(sampled, inserted)) in trace.iter().enumerate() {
            let counted = inserted.saturating_sub(limit.min_stored);
            let high = limit.ratio * (counted + limit.slack) as f64;
            let low = limit.ratio * counted.saturating_sub(limit.slack + batch) as f64;
            assert!(
                sampled as f64 <= high,
                "tick {i}: {sampled} sampled is above {high}"
            );
            assert!(
                sampled as f64 + per_update >= low,
                "tick {i}: {sampled} sampled is below {low}"
            );
        }
    }

    fn limit() -> SampleRateLimit {
        SampleRateLimit {
            ratio: 8.0,
            slack: 1000,
            min_stored: 500,
        }
    }

    #[test]
    fn a_slow_learner_holds_the_collectors_back() {
        let limit = limit();
        // The collector could insert 64 steps a tick, 512 sampled steps' worth; the learner
        // samples 640 every 4 ticks (160 a tick): without the limit the ratio would be 2.5.
        let trace = run(&limit, 40_000, 4, 1, (640, 64, 10));
        assert_in_band(&limit, &trace, (640, 640));
        let (sampled, inserted) = trace[trace.len() - 1];
        let held = limit.held(sampled, inserted);
        assert!((held - 8.0).abs() < 0.2, "held {held}");
        // The learner waited only for the first 500 steps: it sampled on every fourth tick
        // from tick 12 on (the first 640 steps commit at tick 9).
        assert_eq!(sampled, 640 * 9_997);
    }

    #[test]
    fn slow_collectors_hold_the_learner_back() {
        let limit = limit();
        // The learner could sample 640 a tick; the collector inserts 16 every 10 ticks
        // (1.6 a tick, 12.8 sampled steps' worth).
        let trace = run(&limit, 40_000, 1, 10, (640, 16, 10));
        assert_in_band(&limit, &trace, (640, 160));
        let (sampled, inserted) = trace[trace.len() - 1];
        let held = limit.held(sampled, inserted);
        assert!((held - 8.0).abs() < 0.5, "held {held}");
        // The collector never waited.
        assert_eq!(inserted, 16 * 4000);
    }

    #[test]
    fn neither_side_waits_for_ever_at_the_narrowest_slack() {
        // ratio × slack is exactly one update.
        let limit = SampleRateLimit {
            ratio: 4.0,
            slack: 160,
            min_stored: 0,
        };
        for (learner_every, collector_every) in [(1, 1), (3, 1), (1, 3), (7, 5)] {
            let trace = run(&limit, 20_000, learner_every, collector_every, (640, 1, 1));
            let (sampled, inserted) = trace[trace.len() - 1];
            let (half_s, half_i) = trace[trace.len() / 2];
            assert!(
                sampled > half_s && inserted > half_i,
                "{learner_every}/{collector_every}: stalled at {sampled} / {inserted}"
            );
            assert_in_band(&limit, &trace, (640, 1));
        }
    }

    #[test]
    fn the_collectors_fill_the_store_before_the_learner_starts() {
        let limit = limit();
        assert!(limit.collector_may_insert(0, 0));
        assert!(limit.collector_may_insert(0, 1500));
        assert!(!limit.collector_may_insert(0, 1501));
        assert!(!limit.learner_may_sample(0, 8001, 500));
        assert!(limit.learner_may_sample(0, 8000, 500));
        assert_eq!(limit.held(100, 400), 0.0);
        assert_eq!(limit.held(800, 600), 8.0);
        let off = Config::from_toml("", "t").unwrap();
        assert_eq!(SampleRateLimit::of(&off), None);
    }
}
