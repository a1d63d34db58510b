//! What a fan-in hands each collector's frames to: the replay's ingest, the bridge's export.

use crate::frame_subscriber::FrameReceived;

/// Whether a newly found collector's frames are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// Subscribe to it and hand its frames to the sink.
    Take,
    /// Leave it alone (asked again at the next discovery).
    Refuse,
}

/// What the drain does after the sink took a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on with this collector's queue.
    Continue,
    /// Leave the rest of this collector's queue for the next round.
    NextStream,
}

/// The receiving end of a [`FanIn`](crate::FanIn): the per-collector state and what happens
/// to each frame are the sink's; discovery, the round-robin drain, the status tick, the
/// wake-up wait and departures are the fan-in's.
pub trait FanInSink {
    /// Why the sink stops the fan-in.
    type Error;

    /// Whether collector `id`, just found, is taken while `connected` others are.
    fn admit(&mut self, id: u32, connected: usize) -> Admit;

    /// Collector `id` is subscribed to: its frames come next. An error stops the fan-in.
    fn joined(&mut self, id: u32) -> Result<(), Self::Error>;

    /// Whether collector `id`'s frames can be taken now; those not taken stay queued (and
    /// their collector waits).
    fn ready(&mut self, _id: u32) -> bool {
        true
    }

    /// Takes one frame of collector `id`; the sample returns to the collector when dropped.
    fn frame(&mut self, id: u32, frame: FrameReceived) -> Result<Flow, Self::Error>;

    /// A drain took `frames` (more than zero) frames in all.
    fn drained(&mut self, _frames: usize) {}

    /// Collector `id` is gone and its last queued frames were handed over.
    fn departed(&mut self, id: u32) -> Result<(), Self::Error>;
}
