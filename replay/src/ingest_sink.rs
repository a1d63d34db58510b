//! What the replay does with each collector's frames: validates them, groups them into
//! unrolls and commits those into the store.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use sacnav_shared::{
    Admit, Config, CountFile, FanInSink, Flow, FrameError, FrameFlags, FrameHeader, FrameReceived,
    RateMeter, validate_frame,
};
use sacnav_store::format::UnrollFlags;
use sacnav_store::{OpenUnroll, Recovery, ShardStore, StepMark, StoreWriteError};

use crate::replay_status::{IngestCounters, RECENT_EPISODES, ReplayStatus};

/// Invalid frames of each kind described in the log before going quiet.
const LOGGED_PER_KIND: u64 = 5;

/// What the next frame of a collector must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    /// Anything valid: a new stream, or after a broken sequence.
    Any,
    /// The given step of the given episode.
    Next { episode: u64, step: u32 },
    /// Step 0 of a new episode.
    Start,
}

struct Stream {
    open: Option<OpenUnroll>,
    expect: Expect,
    frames: u64,
    invalid: u64,
    /// Sum of the rewards of the stream's episode so far.
    episode_return: f64,
}

impl Stream {
    fn new() -> Self {
        Self {
            open: None,
            expect: Expect::Any,
            frames: 0,
            invalid: 0,
            // Not known until an episode's first step is seen.
            episode_return: f64::NAN,
        }
    }
}

fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn reason(e: &FrameError) -> &'static str {
    match e {
        FrameError::Magic { .. } => "magic",
        FrameError::Layout { .. } => "layout",
        FrameError::BodyLength { .. } => "body_length",
        FrameError::CollectorId { .. } => "collector_id",
        FrameError::GoalClass(_) => "goal_class",
        FrameError::Flags { .. } => "flags",
        FrameError::NonFinite(_) => "non_finite",
        FrameError::Checksum { .. } => "checksum",
    }
}

/// The replay's sink of the run's fan-in: the store and every collector's open unroll.
pub(crate) struct IngestSink {
    config: Config,
    store: ShardStore,
    recovery: Recovery,
    streams: BTreeMap<u32, Stream>,
    /// Each collector's last step stored (committed, or in its open unroll): a frame at or
    /// before it is a resend and is not stored again. Kept when a stream ends, so a
    /// collector that comes back (through a restarted bridge) is held to it too; after a
    /// restart of the replay, the last steps of the unrolls the store kept.
    marks: BTreeMap<u32, StepMark>,
    /// (return, success) of the latest finished episodes.
    recent: VecDeque<(f64, bool)>,
    pub(crate) counters: IngestCounters,
    started: Instant,
    rate: RateMeter,
    refused_logged: bool,
    /// Where the store's committed frames are published, if anywhere.
    inserted: Option<CountFile>,
}

impl IngestSink {
    pub(crate) fn new(config: Config, store: ShardStore, recovery: Recovery) -> Self {
        let now = Instant::now();
        let rate = RateMeter::new(now, config.layout.frame_bytes());
        let marks = recovery.last_steps.clone();
        Self {
            config,
            store,
            recovery,
            streams: BTreeMap::new(),
            marks,
            recent: VecDeque::new(),
            counters: IngestCounters::default(),
            started: now,
            rate,
            refused_logged: false,
            inserted: None,
        }
    }

    /// Publishes the store's committed frames to `counter`, now and after every commit.
    pub(crate) fn count_inserts(&mut self, counter: CountFile) {
        counter.set(self.store.counters().committed_frames);
        self.inserted = Some(counter);
    }

    pub(crate) fn streams(&self) -> usize {
        self.streams.len()
    }

    /// Counts (and now and then logs) an invalid frame of collector `id`.
    fn count_invalid(&mut self, id: u32, what: &'static str, detail: impl FnOnce() -> String) {
        let n = self
            .counters
            .invalid_by_reason
            .entry(what.into())
            .or_default();
        *n += 1;
        if *n <= LOGGED_PER_KIND {
            tracing::warn!("dropped a frame from collector {id} ({what}): {}", detail());
        }
        self.counters.invalid += 1;
    }

    /// Validates one frame of `stream` (collector `id`) and appends it to its open unroll,
    /// committing the unroll when the episode ends, the unroll is full or the stream broke.
    fn ingest_frame(
        &mut self,
        stream: &mut Stream,
        id: u32,
        header: &FrameHeader,
        body: &[u8],
    ) -> Result<(), StoreWriteError> {
        if let Err(e) = validate_frame(&self.config.layout, id, header, body) {
            stream.invalid += 1;
            self.count_invalid(id, reason(&e), || e.to_string());
            return Ok(());
        }
        if let Some(mark) = self.marks.get(&id)
            && mark.covers(header.episode_id, header.step)
        {
            let mark = *mark;
            self.counters.duplicates += 1;
            if self.counters.duplicates <= LOGGED_PER_KIND {
                tracing::info!(
                    "collector {id}'s episode {} step {} is stored already (its last stored: \
                     episode {} step {}); not stored again",
                    header.episode_id,
                    header.step,
                    mark.episode,
                    mark.step
                );
            }
            return Ok(());
        }
        let max_unroll = self.config.replay.max_unroll;
        let starts = header.has(FrameFlags::EPISODE_START);
        let fits = match stream.expect {
            Expect::Any => true,
            Expect::Start => starts,
            Expect::Next { episode, step } => {
                starts || (header.episode_id == episode && header.step == step)
            }
        };
        if !fits {
            let expect = stream.expect;
            let open = stream.open.take();
            stream.expect = Expect::Any;
            stream.episode_return = f64::NAN;
            if let Some(open) = open {
                self.commit(open, UnrollFlags::CUT_STREAM);
            }
            stream.invalid += 1;
            self.count_invalid(id, "sequence", || {
                format!(
                    "expected {expect:?}, got episode {} step {}",
                    header.episode_id, header.step
                )
            });
            return Ok(());
        }
        if starts && let Some(open) = stream.open.take() {
            self.commit(open, UnrollFlags::CUT_STREAM);
        }
        let mut open = stream
            .open
            .take()
            .unwrap_or_else(|| OpenUnroll::new(id, header.episode_id, header.step));
        if let Err(e) = self.store.push_frame(&mut open, header, body) {
            // Every slot is pinned by open unrolls: publish them all and try once more.
            self.commit(open, UnrollFlags::CUT_STREAM);
            let ids: Vec<u32> = self.streams.keys().copied().collect();
            for other in ids {
                if let Some(o) = self.streams.get_mut(&other).and_then(|s| s.open.take()) {
                    self.commit(o, UnrollFlags::CUT_STREAM);
                }
            }
            tracing::info!("{e}; committed every open unroll");
            open = OpenUnroll::new(id, header.episode_id, header.step);
            self.store.push_frame(&mut open, header, body)?;
        }
        if self.counters.first_frame_unix_ns == 0 {
            self.counters.first_frame_unix_ns = unix_ns();
        }
        self.counters.frames += 1;
        self.counters.bytes += (FrameHeader::SIZE + body.len()) as u64;
        let ends = header.has(FrameFlags::TERMINAL) || header.has(FrameFlags::TRUNCATED);
        self.marks.insert(
            id,
            StepMark {
                episode: header.episode_id,
                step: header.step,
                ended: ends,
            },
        );
        stream.frames += 1;
        if starts {
            stream.episode_return = 0.0;
        }
        stream.episode_return += f64::from(header.reward);
        if ends && !stream.episode_return.is_nan() {
            let ret = stream.episode_return;
            self.recent
                .push_back((ret, header.has(FrameFlags::SUCCESS)));
            if self.recent.len() > RECENT_EPISODES {
                self.recent.pop_front();
            }
            let n = self.recent.len() as f64;
            self.counters.episodes += 1;
            self.counters.recent_mean_return = self.recent.iter().map(|e| e.0).sum::<f64>() / n;
            self.counters.recent_success_rate =
                self.recent.iter().filter(|e| e.1).count() as f64 / n;
        }
        if ends {
            stream.expect = Expect::Start;
            self.commit(open, UnrollFlags::EPISODE_END);
        } else {
            stream.expect = Expect::Next {
                episode: header.episode_id,
                step: header.step + 1,
            };
            if open.len() >= max_unroll {
                self.commit(open, UnrollFlags::CUT_LENGTH);
            } else {
                stream.open = Some(open);
            }
        }
        Ok(())
    }

    fn commit(&mut self, open: OpenUnroll, flags: u32) {
        if self.store.commit(open, flags).is_some() {
            self.counters.unrolls += 1;
            if let Some(inserted) = &self.inserted {
                inserted.set(self.store.counters().committed_frames);
            }
        }
    }

    /// Commits a stream's open unroll as it stands and forgets the stream.
    pub(crate) fn end_stream(&mut self, id: u32) {
        if let Some(mut stream) = self.streams.remove(&id) {
            if let Some(open) = stream.open.take() {
                self.commit(open, UnrollFlags::CUT_STREAM);
            }
            self.counters.collectors_gone += 1;
        }
    }

    /// Ends every stream (the replay is stopping).
    pub(crate) fn end_all(&mut self) {
        let ids: Vec<u32> = self.streams.keys().copied().collect();
        for id in ids {
            self.end_stream(id);
        }
    }

    pub(crate) fn status(&mut self, state: &'static str) -> ReplayStatus {
        let now = Instant::now();
        let (frames_per_s, gbps) = self.rate.tick(self.counters.frames, now);
        let counters = self.store.counters();
        let live_frames = counters.live_frames;
        let total = self.store.total_slots();
        ReplayStatus {
            state: state.into(),
            pid: std::process::id(),
            uptime_s: now.duration_since(self.started).as_secs_f64(),
            counters: self.counters.clone(),
            frames_per_s,
            gbps,
            live_unrolls: counters.live_unrolls,
            live_frames,
            total_slots: total,
            fill: live_frames as f64 / total as f64,
            evicted_unrolls: counters.evicted_unrolls,
            recovered_unrolls: self.recovery.unrolls,
            discarded_on_recovery: self.recovery.discarded,
            streams: self
                .streams
                .iter()
                .map(|(id, s)| (*id, s.frames, s.invalid))
                .collect(),
        }
    }
}

impl FanInSink for IngestSink {
    type Error = StoreWriteError;

    fn admit(&mut self, id: u32, connected: usize) -> Admit {
        if connected < self.config.replay.max_collectors as usize {
            return Admit::Take;
        }
        if !self.refused_logged {
            tracing::warn!(
                "refusing collector {id}: replay.max_collectors = {} are connected",
                self.config.replay.max_collectors
            );
            self.refused_logged = true;
        }
        Admit::Refuse
    }

    fn joined(&mut self, id: u32) -> Result<(), StoreWriteError> {
        self.streams.insert(id, Stream::new());
        Ok(())
    }

    fn frame(&mut self, id: u32, frame: FrameReceived) -> Result<Flow, StoreWriteError> {
        // The stream is taken out of the map while its frame is ingested, so that committing
        // (which needs the whole sink) and the stream's state never borrow each other.
        let mut stream = self.streams.remove(&id).unwrap_or_else(Stream::new);
        let header = *frame.user_header();
        let result = self.ingest_frame(&mut stream, id, &header, frame.payload());
        self.streams.insert(id, stream);
        result.map(|()| Flow::Continue)
    }

    fn drained(&mut self, _frames: usize) {
        self.counters.last_frame_unix_ns = unix_ns();
    }

    fn departed(&mut self, id: u32) -> Result<(), StoreWriteError> {
        self.end_stream(id);
        Ok(())
    }
}
