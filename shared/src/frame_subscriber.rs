//! Receiving one collector's frames: the replay's end of a frame service, and how the run's
//! collectors are found.

use iceoryx2::port::ReceiveError;
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;

use crate::config::Config;
use crate::header::FrameHeader;
use crate::run::{FrameService, RunIpc, RunIpcError};

/// Why a collector's frame service cannot be subscribed to.
#[derive(Debug, thiserror::Error)]
pub enum FrameSubscribeError {
    /// The collector's service could not be opened.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The subscriber could not be created.
    #[error("iceoryx2: subscribing to collector {id}")]
    Subscriber {
        /// The collector.
        id: u32,
        /// iceoryx2's error.
        #[source]
        source: SubscriberCreateError,
    },
}

/// A received frame, borrowed from shared memory until dropped: the header is
/// `sample.user_header()`, the body `sample.payload()`.
pub type FrameReceived = Sample<ipc::Service, [u8], FrameHeader>;

/// The subscribing side of one collector's frame service.
#[derive(Debug)]
pub struct FrameSubscriber {
    id: u32,
    service: FrameService,
    subscriber: Subscriber<ipc::Service, [u8], FrameHeader>,
}

impl FrameSubscriber {
    /// Subscribes `node` to collector `id`'s frames, with the queue the run's config sizes
    /// (`replay.subscriber_buffer`).
    pub fn open(
        node: &Node<ipc::Service>,
        id: u32,
        config: &Config,
    ) -> Result<Self, FrameSubscribeError> {
        let service = RunIpc::frames_service(node, id, config)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(config.replay.subscriber_buffer as usize)
            .create()
            .map_err(|source| FrameSubscribeError::Subscriber { id, source })?;
        Ok(Self {
            id,
            service,
            subscriber,
        })
    }

    /// The collector whose frames these are.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// The oldest queued frame, if any.
    pub fn receive(&self) -> Result<Option<FrameReceived>, ReceiveError> {
        self.subscriber.receive()
    }

    /// Publishers attached to the service now (0 once the collector is gone and cleaned up).
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}
