//! What the export does with each local collector's frames: puts them on zenoh, one
//! publisher per collector, while the import subscribes.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use sacnav_shared::{Admit, FanInSink, Flow, FrameHeader, FrameReceived, RateMeter};
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

use crate::bridge_keys::BridgeKeys;
use crate::bridge_status::ExportStatus;
use crate::export_error::{ExportError, zenoh_error};
use crate::id_range::IdRange;
use crate::weights_counters::WeightsCounters;
use crate::wire::frame_message;

/// The export's sink of the local run's fan-in, and what its status reports.
pub(crate) struct ExportSink {
    session: Session,
    keys: BridgeKeys,
    ids: IdRange,
    out: BTreeMap<u32, Publisher<'static>>,
    /// Collectors found outside `ids`, each logged once.
    outside: Vec<u32>,
    /// The latest status; its `frames` and `bytes` count what was passed to zenoh.
    status: ExportStatus,
    started: Instant,
    rate: RateMeter,
    weights: Arc<WeightsCounters>,
}

impl ExportSink {
    /// Carries collectors `ids` of an export that started at `started` (frames of
    /// `frame_bytes`), over `session`; `weights` are the counters of its weights thread.
    pub(crate) fn new(
        session: Session,
        keys: BridgeKeys,
        ids: IdRange,
        started: Instant,
        frame_bytes: usize,
        weights: Arc<WeightsCounters>,
    ) -> Self {
        Self {
            session,
            keys,
            ids,
            out: BTreeMap::new(),
            outside: Vec::new(),
            status: ExportStatus {
                state: "running".into(),
                pid: std::process::id(),
                ids: ids.to_string(),
                ..ExportStatus::default()
            },
            started,
            rate: RateMeter::new(Instant::now(), frame_bytes),
            weights,
        }
    }

    /// Frames passed to zenoh so far.
    pub(crate) fn frames(&self) -> u64 {
        self.status.frames
    }

    /// The collectors whose frames are carried now.
    pub(crate) fn collectors(&self) -> Vec<u32> {
        self.out.keys().copied().collect()
    }

    /// The status now, in `state`.
    pub(crate) fn status(&mut self, state: &'static str) -> ExportStatus {
        let now = Instant::now();
        let (frames_per_s, gbps) = self.rate.tick(self.status.frames, now);
        let version = self.weights.version.load(Ordering::Relaxed);
        let connected = self.session.info().peers_zid().wait().next().is_some();
        self.status = ExportStatus {
            state: state.into(),
            uptime_s: now.duration_since(self.started).as_secs_f64(),
            connected,
            frames_per_s,
            gbps,
            collectors: self.collectors(),
            outside_range: self.outside.clone(),
            weights_version: version.checked_sub(1),
            weights_forwarded: self.weights.forwarded.load(Ordering::Relaxed),
            weights_refused: self.weights.refused.load(Ordering::Relaxed),
            ..std::mem::take(&mut self.status)
        };
        self.status.clone()
    }
}

impl FanInSink for ExportSink {
    type Error = ExportError;

    fn admit(&mut self, id: u32, _connected: usize) -> Admit {
        if self.ids.contains(id) {
            return Admit::Take;
        }
        if !self.outside.contains(&id) {
            tracing::warn!(
                "collector {id} is outside this export's ids {}; its frames are not carried",
                self.ids
            );
            self.outside.push(id);
        }
        Admit::Refuse
    }

    fn joined(&mut self, id: u32) -> Result<(), ExportError> {
        let out = self
            .session
            .declare_publisher(self.keys.frames(id))
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(zenoh_error(format!("the publisher of collector {id}")))?;
        self.out.insert(id, out);
        Ok(())
    }

    /// Only while the import subscribes: a stream it does not take stays queued, so that its
    /// collector blocks instead of losing frames.
    fn ready(&mut self, id: u32) -> bool {
        self.out
            .get(&id)
            .is_some_and(|out| out.matching_status().wait().is_ok_and(|m| m.matching()))
    }

    fn frame(&mut self, id: u32, frame: FrameReceived) -> Result<Flow, ExportError> {
        let header: FrameHeader = *frame.user_header();
        let message = frame_message(&header, frame.payload());
        // The collector's sample goes back before zenoh sends the copy.
        drop(frame);
        let Some(out) = self.out.get(&id) else {
            return Ok(Flow::NextStream);
        };
        let bytes = message.len() as u64;
        if let Err(e) = out.put(message).wait() {
            // Only a closed session fails a blocking put: the frame is lost with the
            // connection, and the replay ends the broken unroll.
            tracing::warn!("zenoh put for collector {id} failed: {e}");
            return Ok(Flow::NextStream);
        }
        self.status.frames += 1;
        self.status.bytes += bytes;
        Ok(Flow::Continue)
    }

    fn departed(&mut self, id: u32) -> Result<(), ExportError> {
        if let Some(out) = self.out.remove(&id) {
            // Tells the import the collector is gone, so that the replay ends its stream and
            // commits the unroll it was writing, as for a local collector.
            let _ = out.delete().wait();
        }
        Ok(())
    }
}
