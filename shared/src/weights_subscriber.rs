//! Receiving the learner's published policy weights.

use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;

use crate::run::{RunIpc, RunIpcError, WeightsService};
use crate::weights_header::WeightsHeader;

/// Why the weights service cannot be joined.
#[derive(Debug, thiserror::Error)]
pub enum WeightsSubscribeError {
    /// The run's iceoryx2 resources could not be set up.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The subscriber could not be created.
    #[error("iceoryx2: creating the weights subscriber")]
    Subscriber(#[source] SubscriberCreateError),
}

/// A collector's side of the weights service.
#[derive(Debug)]
pub struct WeightsSubscriber {
    _node: Node<ipc::Service>,
    _service: WeightsService,
    subscriber: Subscriber<ipc::Service, [u8], WeightsHeader>,
    config_hash: u64,
    refused: u64,
}

impl WeightsSubscriber {
    /// Joins run `run`'s weights service as node `name`, accepting blobs for networks of
    /// `config_hash`.
    pub fn connect(
        run: &RunIpc,
        name: &str,
        config_hash: u64,
    ) -> Result<Self, WeightsSubscribeError> {
        let node = run.node(name)?;
        let service = RunIpc::weights_service(&node)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(WeightsSubscribeError::Subscriber)?;
        Ok(Self {
            _node: node,
            _service: service,
            subscriber,
            config_hash,
            refused: 0,
        })
    }

    /// The newest intact blob received since the last call, as (version, bytes); blobs that
    /// fail their checks are counted in [`WeightsSubscriber::refused`] and skipped.
    pub fn newest(&mut self) -> Option<(u64, Vec<u8>)> {
        let hash = self.config_hash;
        self.newest_where(|_| hash)
            .map(|(header, bytes)| (header.version, bytes))
    }

    /// The newest blob received since the last call that is intact (its magic, length and
    /// checksum hold), whatever network it is for, with its header as the learner wrote it:
    /// what a bridge passes on to another host, whose collectors check the network.
    pub fn newest_sealed(&mut self) -> Option<(WeightsHeader, Vec<u8>)> {
        self.newest_where(|header| header.config_hash)
    }

    /// The newest blob that matches its header for the network hash `network` gives for it;
    /// the others are counted as refused.
    fn newest_where(
        &mut self,
        network: impl Fn(&WeightsHeader) -> u64,
    ) -> Option<(WeightsHeader, Vec<u8>)> {
        let mut newest = None;
        while let Ok(Some(sample)) = self.subscriber.receive() {
            let header = *sample.user_header();
            let bytes: &[u8] = sample.payload();
            if header.matches(bytes, network(&header)) {
                newest = Some((header, bytes.to_vec()));
            } else {
                self.refused += 1;
            }
        }
        newest
    }

    /// Blobs refused so far (wrong network, length or checksum).
    pub fn refused(&self) -> u64 {
        self.refused
    }
}
