//! The replay's ingest loop: the run's fan-in of collector frames into the store's sink.

use std::sync::atomic::AtomicBool;

use sacnav_shared::{Config, CountFile, FanIn, FanInError, RunIpc};
use sacnav_store::{Recovery, ShardStore, StoreWriteError};

use crate::ingest_sink::IngestSink;
use crate::replay_status::{IngestCounters, ReplayStatus};

/// Why the ingest loop stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The run's iceoryx2 side could not be joined.
    #[error(transparent)]
    FanIn(#[from] FanInError),
    /// The store refused a frame.
    #[error(transparent)]
    Store(#[from] StoreWriteError),
}

/// The replay's ingest side: discovers collectors, validates their frames, groups them into
/// unrolls and commits those into the store.
pub struct Ingest {
    fan_in: FanIn,
    sink: IngestSink,
}

impl std::fmt::Debug for Ingest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ingest")
            .field("streams", &self.sink.streams())
            .field("counters", &self.sink.counters)
            .finish()
    }
}

impl Ingest {
    /// Joins the run's iceoryx2 resources (cleaning those of dead processes) around `store`.
    pub fn new(
        run: RunIpc,
        config: Config,
        store: ShardStore,
        recovery: Recovery,
    ) -> Result<Self, IngestError> {
        let fan_in = FanIn::new("replay", run, config.clone())?;
        let cleaned = fan_in.cleaned_at_start();
        if cleaned > 0 {
            tracing::info!("removed the resources of {cleaned} dead processes");
        }
        Ok(Self {
            fan_in,
            sink: IngestSink::new(config, store, recovery),
        })
    }

    /// Sets `counter` to the frames the store has committed, now and after every commit: the
    /// replay's half of `learner.sample_ratio`, which the collectors read.
    pub fn count_inserts(mut self, counter: CountFile) -> Self {
        self.sink.count_inserts(counter);
        self
    }

    /// Counters so far.
    pub fn counters(&self) -> &IngestCounters {
        &self.sink.counters
    }

    /// Runs until `stop` is set, calling `on_status` every status period and once at the end.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        mut on_status: impl FnMut(&ReplayStatus),
    ) -> Result<(), IngestError> {
        self.fan_in.run(&mut self.sink, stop, |sink, _| {
            sink.counters.collectors = sink.streams();
            on_status(&sink.status("running"));
            Ok(())
        })?;
        self.sink.end_all();
        // Processes that died while the replay ran leave no files once it is gone.
        let cleaned = self.fan_in.clean_dead_nodes();
        if cleaned > 0 {
            tracing::info!("removed the resources of {cleaned} dead processes as it stopped");
        }
        on_status(&self.sink.status("stopped"));
        Ok(())
    }
}
