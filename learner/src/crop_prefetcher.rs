//! Sampling the next batches on a thread of their own while the current update runs.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use sacnav_shared::CropBatch;
use sacnav_store::{CropSampler, SampleError};

/// Batches sampled ahead.
const AHEAD: usize = 2;

/// A sampler thread that keeps up to two batches ready. Batches come back to it through
/// [`CropPrefetcher::recycle`], so their buffers are reused and nothing is allocated per batch.
#[derive(Debug)]
pub struct CropPrefetcher {
    ready: Receiver<Result<CropBatch, SampleError>>,
    free: SyncSender<CropBatch>,
    thread: Option<JoinHandle<()>>,
    waited: Duration,
}

impl CropPrefetcher {
    /// Starts sampling from `sampler` into `template`-shaped batches (it and one more copy of it
    /// circulate, plus one being sampled).
    pub fn spawn(mut sampler: CropSampler, template: CropBatch) -> Self {
        let (ready_tx, ready) = sync_channel(AHEAD);
        let (free, free_rx) = sync_channel::<CropBatch>(AHEAD + 1);
        for _ in 0..AHEAD {
            let _ = free.send(template.clone());
        }
        let _ = free.send(template);
        let thread = std::thread::Builder::new()
            .name("crop-sampler".into())
            .spawn(move || {
                while let Ok(mut batch) = free_rx.recv() {
                    let result = sampler.sample(&mut batch).map(|()| batch);
                    let failed = result.is_err();
                    if ready_tx.send(result).is_err() || failed {
                        return;
                    }
                }
            })
            .ok();
        Self {
            ready,
            free,
            thread,
            waited: Duration::ZERO,
        }
    }

    /// The next sampled batch; the time spent waiting for it is added to
    /// [`CropPrefetcher::waited`].
    pub fn next_batch(&mut self) -> Result<CropBatch, SampleError> {
        let t = Instant::now();
        let got = self.ready.recv();
        self.waited += t.elapsed();
        match got {
            Ok(result) => result,
            Err(_) => Err(SampleError::Empty),
        }
    }

    /// Hands a used batch back for sampling into.
    pub fn recycle(&self, batch: CropBatch) {
        let _ = self.free.send(batch);
    }

    /// Total time [`CropPrefetcher::next_batch`] waited.
    pub fn waited(&self) -> Duration {
        self.waited
    }
}

impl Drop for CropPrefetcher {
    fn drop(&mut self) {
        // Closing the free channel ends the thread after its current batch.
        let (dead, _) = sync_channel(1);
        self.free = dead;
        while self.ready.try_recv().is_ok() {}
        if let Some(t) = self.thread.take() {
            // Unblock a send into a full ready channel, then join.
            while !t.is_finished() {
                while self.ready.try_recv().is_ok() {}
                std::thread::sleep(Duration::from_millis(1));
            }
            let _ = t.join();
        }
    }
}
