//! Publishing the actor's weights to the collectors through iceoryx2.

use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::*;

use crate::run::{RunIpc, RunIpcError, WeightsService};
use crate::weights_header::WeightsHeader;

/// Why weights cannot be published.
#[derive(Debug, thiserror::Error)]
pub enum WeightsPublishError {
    /// The run's iceoryx2 resources could not be set up.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The publisher could not be created.
    #[error("iceoryx2: creating the weights publisher")]
    Publisher(#[source] PublisherCreateError),
    /// No sample of the blob's size could be loaned.
    #[error("iceoryx2: loaning a sample for the weights")]
    Loan(#[source] LoanError),
    /// The blob could not be sent.
    #[error("iceoryx2: sending the weights")]
    Send(#[source] SendError),
}

/// The learner's side of the weights service: each blob is written once, in place, into a
/// loaned sample; the service keeps the newest for collectors that attach later.
#[derive(Debug)]
pub struct WeightsPublisher {
    _node: Node<ipc::Service>,
    _service: WeightsService,
    publisher: Publisher<ipc::Service, [u8], WeightsHeader>,
    config_hash: u64,
}

impl WeightsPublisher {
    /// Connects to run `run`'s weights service, for blobs of networks of `config_hash`.
    pub fn connect(run: &RunIpc, config_hash: u64) -> Result<Self, WeightsPublishError> {
        let node = run.node("learner")?;
        RunIpc::cleanup_dead_nodes(&node);
        let service = RunIpc::weights_service(&node)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(1 << 20)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(WeightsPublishError::Publisher)?;
        Ok(Self {
            _node: node,
            _service: service,
            publisher,
            config_hash,
        })
    }

    /// Hands the newest published blob to collectors that attached since (iceoryx2 delivers a
    /// service's history when the publisher updates its connections); call it now and then
    /// while no new weights are published.
    pub fn serve_late_subscribers(&self) {
        let _ = self.publisher.update_connections();
    }

    /// Publishes `record` under `header` as it came (from another host's learner, through a
    /// bridge): the header is not made anew, so the collectors check the learner's own
    /// checksum and network hash. Returns how many collectors received it now.
    pub fn forward(
        &mut self,
        header: &WeightsHeader,
        record: &[u8],
    ) -> Result<usize, WeightsPublishError> {
        let _ = self.publisher.update_connections();
        let mut sample = self
            .publisher
            .loan_slice_uninit(record.len())
            .map_err(WeightsPublishError::Loan)?;
        *sample.user_header_mut() = *header;
        let sample = sample.write_from_slice(record);
        sample.send().map_err(WeightsPublishError::Send)
    }

    /// Publishes `record` (the actor's burn record) as `version`; returns how many collectors
    /// received it now (the newest also waits for those that attach later).
    pub fn publish(&mut self, version: u64, record: &[u8]) -> Result<usize, WeightsPublishError> {
        let header = WeightsHeader::new(version, record, self.config_hash);
        self.forward(&header, record)
    }
}
