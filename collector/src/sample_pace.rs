//! A collector's half of the run's sample-to-insert ratio: it waits while the store holds
//! more steps than the learner's sampling allows (`learner.sample_ratio`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sacnav_shared::{RunDir, SampleRateLimit};
use sacnav_store::{
    SampleCountView, SampleCounterError, StoreCounterView, StoreCounters, StoreOpenError,
};

/// Why a collector could not keep pace with the learner.
#[derive(Debug, thiserror::Error)]
pub enum SamplePaceError {
    /// The store is there but cannot be read.
    #[error("reading the store's counters to hold learner.sample_ratio")]
    Store(#[source] StoreOpenError),
    /// The learner's sample counter is there but cannot be read.
    #[error("reading the learner's sample counter to hold learner.sample_ratio")]
    Counter(#[source] SampleCounterError),
}

/// Waits before each step of a collector while it is ahead of the learner by more than the
/// limit's slack. Until the replay has created its store nothing is inserted, and until the
/// learner has created its counter nothing is sampled: the collectors fill the store to
/// `min_stored_steps` + slack and then wait for the learner.
#[derive(Debug)]
pub struct SamplePace {
    limit: SampleRateLimit,
    dir: RunDir,
    store: Option<StoreCounterView>,
    sampled: Option<SampleCountView>,
    waited: Duration,
}

impl SamplePace {
    /// The pace of run directory `dir` under `limit`.
    pub fn new(dir: &RunDir, limit: SampleRateLimit) -> Self {
        Self {
            limit,
            dir: dir.clone(),
            store: None,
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
        let Some(counters) = self.store_counters()? else {
            return Ok(true);
        };
        if self.sampled.is_none() {
            self.sampled = SampleCountView::open(&self.dir.sample_counter())
                .map_err(SamplePaceError::Counter)?;
        }
        let sampled = self.sampled.as_ref().map_or(0, SampleCountView::get);
        Ok(self
            .limit
            .collector_may_insert(sampled, counters.committed_frames))
    }

    /// The store's counters; `None` while the replay has not created the store.
    fn store_counters(&mut self) -> Result<Option<StoreCounters>, SamplePaceError> {
        if self.store.is_none() {
            match StoreCounterView::open(self.dir.root()) {
                Ok(view) => self.store = Some(view),
                Err(StoreOpenError::Missing(_)) => return Ok(None),
                Err(StoreOpenError::Io { source, .. })
                    if source.kind() == std::io::ErrorKind::NotFound =>
                {
                    return Ok(None);
                }
                Err(e) => return Err(SamplePaceError::Store(e)),
            }
        }
        Ok(self.store.as_ref().map(StoreCounterView::counters))
    }
}
