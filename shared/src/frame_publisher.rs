//! Publishing frames on the collector's iceoryx2 service: loaned samples written in place,
//! never dropped, with a bounded wait on a dead replay.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::config::Config;
use crate::header::FrameHeader;
use crate::run::{FrameService, RunIpc, RunIpcError};
use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::notifier::{Notifier, NotifierCreateError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, LoanError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use serde::Serialize;

/// Retries of a send into a full replay queue before the collector starts to sleep.
const BACKPRESSURE_SPINS: u64 = 8;
/// Sleep between later retries: short next to the time the replay takes to drain a queue.
const BACKPRESSURE_NAP: Duration = Duration::from_micros(50);
/// How long a collector may go without loaning a sample before it gives up.
const LOAN_GIVE_UP: Duration = Duration::from_secs(30);

/// Why frames cannot be published.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// Setting up the run's iceoryx2 resources failed.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The publisher could not be created.
    #[error("iceoryx2: creating the frame publisher")]
    Publisher(#[source] PublisherCreateError),
    /// The wake-up notifier could not be created.
    #[error("iceoryx2: creating the wake-up notifier")]
    Notifier(#[source] NotifierCreateError),
    /// No sample could be loaned for a long time.
    #[error("no sample could be loaned for {0:?}")]
    Loan(Duration, #[source] LoanError),
    /// Sending failed for a reason other than a full or dead replay.
    #[error("iceoryx2: sending a frame failed")]
    Send(#[source] SendError),
}

/// Counters of a publisher.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PublishStats {
    /// Frames delivered to at least one replay.
    pub frames: u64,
    /// Frames written again because a send reached no replay.
    pub resends: u64,
    /// Times a replay was presumed dead after the bounded wait and dead nodes were cleaned.
    pub reconnects: u64,
}

/// A loaned frame sample: the header and the body bytes are written in place, then it is sent.
pub type FrameSample = SampleMut<ipc::Service, [u8], FrameHeader>;

/// The publishing side of one collector.
#[derive(Debug)]
pub struct FramePublisher {
    node: Node<ipc::Service>,
    service: FrameService,
    publisher: Publisher<ipc::Service, [u8], FrameHeader>,
    notifier: Notifier<ipc::Service>,
    body_bytes: usize,
    send_timeout: Duration,
    stats: PublishStats,
}

impl FramePublisher {
    /// Creates collector `collector_id`'s node, frame service, publisher and wake notifier.
    pub fn connect(run: &RunIpc, config: &Config, collector_id: u32) -> Result<Self, PublishError> {
        let node = run.node(&format!("collector-{collector_id}"))?;
        RunIpc::cleanup_dead_nodes(&node);
        let service = RunIpc::frames_service(&node, collector_id, config)?;
        let timeout = config.collector.send_timeout();
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(config.layout.body_bytes())
            .max_loaned_samples(1)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            // Wait while the replay's queue is full, but not forever: past the timeout the
            // sample is withheld from that replay, `send` reports it, and the frame is re-sent.
            .set_backpressure_handler(move |info: &BackpressureInfo| {
                if info.elapsed_time >= timeout {
                    return BackpressureAction::DiscardData;
                }
                if info.retries >= BACKPRESSURE_SPINS {
                    // Sleep instead of spinning: on a shared machine the replay needs the core.
                    std::thread::sleep(BACKPRESSURE_NAP);
                }
                BackpressureAction::Retry
            })
            .create()
            .map_err(PublishError::Publisher)?;
        let wake = RunIpc::wake_service(&node, config)?;
        let notifier = wake
            .notifier_builder()
            .default_event_id(RunIpc::frame_event())
            .create()
            .map_err(PublishError::Notifier)?;
        Ok(Self {
            node,
            service,
            publisher,
            notifier,
            body_bytes: config.layout.body_bytes(),
            send_timeout: timeout,
            stats: PublishStats::default(),
        })
    }

    /// Counters so far.
    pub fn stats(&self) -> PublishStats {
        self.stats
    }

    /// Publishers of this collector's service besides this one: live ones, or dead ones that
    /// dead-node cleanup has not removed yet (a second live one means the id is in use).
    pub fn other_publishers(&self) -> usize {
        self.service
            .dynamic_config()
            .number_of_publishers()
            .saturating_sub(1)
    }

    /// Whether a replay subscribes to this collector.
    pub fn has_replay(&self) -> bool {
        self.service.dynamic_config().number_of_subscribers() > 0
    }

    /// Publishes one frame that `fill` writes in place into a loaned sample. `fill` must write
    /// the same frame each time it is called: a frame that reached no replay (none attached yet,
    /// a dead or stalled one) is written and sent again until one takes it, or `stop` is set.
    ///
    /// Returns false when stopped before the frame was delivered.
    pub fn publish(
        &mut self,
        stop: &AtomicBool,
        mut fill: impl FnMut(&mut FrameHeader, &mut [u8]),
    ) -> Result<bool, PublishError> {
        loop {
            let Some(mut sample) = self.loan(stop)? else {
                return Ok(false);
            };
            let mut header: FrameHeader = bytemuck::Zeroable::zeroed();
            fill(&mut header, sample.payload_mut());
            *sample.user_header_mut() = header;
            if self.send(sample)? {
                return Ok(true);
            }
        }
    }

    /// Loans a sample to write a frame into, once a replay is attached: the first half of
    /// [`FramePublisher::publish`], for callers that fill several publishers' samples at once
    /// (batched rendering). `None` when `stop` was set first.
    pub fn loan(&mut self, stop: &AtomicBool) -> Result<Option<FrameSample>, PublishError> {
        let mut loan_failing_since: Option<Instant> = None;
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            if !self.has_replay() {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            match self.publisher.loan_slice_uninit(self.body_bytes) {
                // SAFETY: the payload is shared memory that the OS zero-filled when it was
                // mapped and that only ever holds fully written frames since, so every byte is
                // initialised; the caller overwrites them with the new frame before sending.
                Ok(sample) => return Ok(Some(unsafe { sample.assume_init() })),
                Err(e) => {
                    let since = *loan_failing_since.get_or_insert_with(Instant::now);
                    if since.elapsed() > LOAN_GIVE_UP {
                        return Err(PublishError::Loan(LOAN_GIVE_UP, e));
                    }
                    RunIpc::cleanup_dead_nodes(&self.node);
                    let _ = self.publisher.update_connections();
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
        }
    }

    /// Sends a sample from [`FramePublisher::loan`] whose header and body the caller wrote.
    /// True when a replay took it; false when none did (the caller writes the frame again,
    /// into a new loan, e.g. with [`FramePublisher::publish`]).
    pub fn send(&mut self, sample: FrameSample) -> Result<bool, PublishError> {
        let started = Instant::now();
        let sent = sample.send();
        if started.elapsed() >= self.send_timeout / 2 {
            // A send that waited this long met a dead or stalled replay: clean up dead nodes
            // now so the next frame does not wait on it again.
            if RunIpc::cleanup_dead_nodes(&self.node) > 0 {
                self.stats.reconnects += 1;
            }
            let _ = self.publisher.update_connections();
        }
        match sent {
            Ok(n) if n > 0 => {
                self.stats.frames += 1;
                // A lost wake-up only delays the replay until its next periodic tick.
                let _ = self.notifier.notify();
                Ok(true)
            }
            Ok(_) => {
                // Nobody took it: a replay is attaching, or the only one is dead or stalled past
                // the bounded wait. Clean dead nodes; the caller sends the same frame again.
                self.stats.resends += 1;
                if RunIpc::cleanup_dead_nodes(&self.node) > 0 {
                    self.stats.reconnects += 1;
                }
                let _ = self.publisher.update_connections();
                std::thread::sleep(Duration::from_millis(1));
                Ok(false)
            }
            Err(e) => Err(PublishError::Send(e)),
        }
    }
}
