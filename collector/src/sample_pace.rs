//! A collector's half of the run's sample-to-insert ratio: it waits while the store holds
//! more steps than the learner's sampling allows (`learner.sample_ratio`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sacnav_shared::{CountFileError, CountView, RunDir, SampleRateLimit};

/// Why a collector could not keep pace with the learner.
#[derive(Debug, thiserror::Error)]
pub enum SamplePaceError {
    /// The replay's count of committed frames is there but cannot be read.
    #[error("reading the replay's count of committed frames to hold learner.sample_ratio")]
    Inserted(#[source] CountFileError),
    /// The learner's count of sampled steps is there but cannot be read.
    #[error("reading the learner's count of sampled steps to hold learner.sample_ratio")]
    Sampled(#[source] CountFileError),
}

/// Waits before each step of a collector while it is ahead of the learner by more than the
/// limit's slack. It reads two count files of the run directory, never the store: the frames
/// the replay has committed ([`RunDir::insert_counter`]) and the steps the learner has sampled
/// ([`RunDir::sample_counter`]). Until the replay has written its count nothing is inserted,
/// and until the learner has written its count nothing is sampled: the collectors fill the
/// store to `min_stored_steps` + slack and then wait for the learner.
#[derive(Debug)]
pub struct SamplePace {
    limit: SampleRateLimit,
    dir: RunDir,
    inserted: Option<CountView>,
    sampled: Option<CountView>,
    waited: Duration,
}

impl SamplePace {
    /// The pace of run directory `dir` under `limit`.
    pub fn new(dir: &RunDir, limit: SampleRateLimit) -> Self {
        Self {
            limit,
            dir: dir.clone(),
            inserted: None,
            sampled: None,
            waited: Duration::ZERO,
        }
    }

    /// Waits until the collectors may insert; false when `stop` was raised or `deadline`
    /// passed first.
    pub fn wait(
        &mut self,
        stop: &AtomicBool,
        deadline: Option<Instant>,
    ) -> Result<bool, SamplePaceError> {
        if self.may_insert()? {
            return Ok(true);
        }
        let start = Instant::now();
        let go = loop {
            if stop.load(Ordering::Relaxed) || deadline.is_some_and(|d| Instant::now() >= d) {
                break false;
            }
            std::thread::sleep(Duration::from_millis(2));
            if self.may_insert()? {
                break true;
            }
        };
        self.waited += start.elapsed();
        Ok(go)
    }

    /// Time spent waiting for the learner so far.
    pub fn waited(&self) -> Duration {
        self.waited
    }

    fn may_insert(&mut self) -> Result<bool, SamplePaceError> {
        if self.inserted.is_none() {
            self.inserted =
                CountView::open(&self.dir.insert_counter()).map_err(SamplePaceError::Inserted)?;
        }
        let Some(inserted) = self.inserted.as_ref().map(CountView::get) else {
            return Ok(true);
        };
        if self.sampled.is_none() {
            self.sampled =
                CountView::open(&self.dir.sample_counter()).map_err(SamplePaceError::Sampled)?;
        }
        let sampled = self.sampled.as_ref().map_or(0, CountView::get);
        Ok(self.limit.collector_may_insert(sampled, inserted))
    }
}
