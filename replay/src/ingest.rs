//! The replay's ingest loop: discovers collectors, validates their frames, groups them into
//! unrolls and commits those into the store.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::prelude::*;
use sacnav_shared::{
    Config, FrameError, FrameFlags, FrameHeader, FrameSubscribeError, FrameSubscriber,
    PublisherPresence, RateMeter, RunIpc, RunIpcError, WakeService, validate_frame,
};

use crate::replay_status::{IngestCounters, RECENT_EPISODES, ReplayStatus};

use sacnav_store::format::UnrollFlags;
use sacnav_store::{OpenUnroll, Recovery, ShardStore, StoreWriteError};

/// Frames taken from one collector before the others get a turn.
const BATCH_PER_STREAM: usize = 64;
/// Invalid frames of each kind described in the log before going quiet.
const LOGGED_PER_KIND: u64 = 5;

/// Why the ingest loop stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// iceoryx2 setup failed.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The wake-up listener could not be created.
    #[error("iceoryx2: creating the wake-up listener")]
    Listener(#[source] ListenerCreateError),
    /// A collector's frames could not be subscribed to.
    #[error(transparent)]
    Subscribe(#[from] FrameSubscribeError),
    /// The store refused a frame.
    #[error(transparent)]
    Store(#[from] StoreWriteError),
}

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
    frames_in: FrameSubscriber,
    open: Option<OpenUnroll>,
    expect: Expect,
    presence: PublisherPresence,
    frames: u64,
    invalid: u64,
    /// Sum of the rewards of the stream's episode so far.
    episode_return: f64,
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

/// The replay's ingest side.
pub struct Ingest {
    node: Node<ipc::Service>,
    run: RunIpc,
    config: Config,
    store: ShardStore,
    recovery: Recovery,
    listener: Listener<ipc::Service>,
    _wake: WakeService,
    streams: BTreeMap<u32, Stream>,
    /// (return, success) of the latest finished episodes.
    recent: std::collections::VecDeque<(f64, bool)>,
    counters: IngestCounters,
    started: Instant,
    rate: RateMeter,
    refused_logged: bool,
}

impl std::fmt::Debug for Ingest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ingest")
            .field("streams", &self.streams.len())
            .field("counters", &self.counters)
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
        let node = run.node("replay")?;
        let cleaned = RunIpc::cleanup_dead_nodes(&node);
        if cleaned > 0 {
            eprintln!("replay: removed the resources of {cleaned} dead processes");
        }
        let wake = RunIpc::wake_service(&node, &config)?;
        let listener = wake
            .listener_builder()
            .create()
            .map_err(IngestError::Listener)?;
        let now = Instant::now();
        let rate = RateMeter::new(now, config.layout.frame_bytes());
        Ok(Self {
            node,
            run,
            config,
            store,
            recovery,
            listener,
            _wake: wake,
            streams: BTreeMap::new(),
            recent: std::collections::VecDeque::new(),
            counters: IngestCounters::default(),
            started: now,
            rate,
            refused_logged: false,
        })
    }

    /// Counters so far.
    pub fn counters(&self) -> &IngestCounters {
        &self.counters
    }

    /// Runs until `stop` is set, calling `on_status` every status period and once at the end.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        mut on_status: impl FnMut(&ReplayStatus),
    ) -> Result<(), IngestError> {
        let interval = self.config.replay.status_interval;
        let mut next_tick = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= next_tick {
                self.discover();
                on_status(&self.status("running"));
                next_tick = now + interval;
            }
            if self.drain()? == 0 {
                // Sleeps until a collector signals a frame (or the next tick): no spinning.
                let wait = RunIpc::wake_wait(next_tick, interval);
                let _ = self.listener.timed_wait(|_| {}, wait);
            }
        }
        self.drain()?;
        let ids: Vec<u32> = self.streams.keys().copied().collect();
        for id in ids {
            self.end_stream(id);
        }
        on_status(&self.status("stopped"));
        Ok(())
    }

    /// Receives every queued frame of every stream; returns how many were taken.
    fn drain(&mut self) -> Result<usize, IngestError> {
        let mut total = 0;
        loop {
            let mut round = 0;
            let ids: Vec<u32> = self.streams.keys().copied().collect();
            for id in ids {
                // The stream is taken out of the map while its frames are ingested, so that
                // committing (which needs the whole ingest) and the stream's state never
                // borrow each other.
                let Some(mut stream) = self.streams.remove(&id) else {
                    continue;
                };
                let mut result = Ok(());
                for _ in 0..BATCH_PER_STREAM {
                    let sample = match stream.frames_in.receive() {
                        Ok(Some(s)) => s,
                        Ok(None) => break,
                        Err(e) => {
                            eprintln!("replay: receive from collector {id} failed: {e}");
                            break;
                        }
                    };
                    round += 1;
                    let header = *sample.user_header();
                    result = self.ingest_frame(&mut stream, id, &header, sample.payload());
                    if result.is_err() {
                        break;
                    }
                }
                self.streams.insert(id, stream);
                result?;
            }
            total += round;
            if round == 0 {
                if total > 0 {
                    self.counters.last_frame_unix_ns = unix_ns();
                }
                return Ok(total);
            }
        }
    }

    /// Counts (and now and then logs) an invalid frame of collector `id`.
    fn count_invalid(&mut self, id: u32, what: &'static str, detail: impl FnOnce() -> String) {
        let n = self.counters.invalid_by_reason.entry(what).or_default();
        *n += 1;
        if *n <= LOGGED_PER_KIND {
            eprintln!(
                "replay: dropped a frame from collector {id} ({what}): {}",
                detail()
            );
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
    ) -> Result<(), IngestError> {
        if let Err(e) = validate_frame(&self.config.layout, id, header, body) {
            stream.invalid += 1;
            self.count_invalid(id, reason(&e), || e.to_string());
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
            eprintln!("replay: {e}; committed every open unroll");
            open = OpenUnroll::new(id, header.episode_id, header.step);
            self.store.push_frame(&mut open, header, body)?;
        }
        if self.counters.first_frame_unix_ns == 0 {
            self.counters.first_frame_unix_ns = unix_ns();
        }
        self.counters.frames += 1;
        self.counters.bytes += (FrameHeader::SIZE + body.len()) as u64;
        let ends = header.has(FrameFlags::TERMINAL) || header.has(FrameFlags::TRUNCATED);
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
        }
    }

    /// Commits a stream's open unroll as it stands and forgets the stream.
    fn end_stream(&mut self, id: u32) {
        if let Some(mut stream) = self.streams.remove(&id) {
            if let Some(open) = stream.open.take() {
                self.commit(open, UnrollFlags::CUT_STREAM);
            }
            self.counters.collectors_gone += 1;
        }
    }

    /// Cleans dead processes' resources, subscribes to new collectors and ends the streams of
    /// collectors that are gone.
    fn discover(&mut self) {
        RunIpc::cleanup_dead_nodes(&self.node);
        for id in self.run.collector_ids() {
            if self.streams.contains_key(&id) {
                continue;
            }
            if self.streams.len() >= self.config.replay.max_collectors as usize {
                if !self.refused_logged {
                    eprintln!(
                        "replay: refusing collector {id}: replay.max_collectors = {} are connected",
                        self.config.replay.max_collectors
                    );
                    self.refused_logged = true;
                }
                continue;
            }
            match self.subscribe(id) {
                Ok(stream) => {
                    self.streams.insert(id, stream);
                }
                Err(e) => eprintln!("replay: cannot subscribe to collector {id}: {e}"),
            }
        }
        let now = Instant::now();
        let mut gone = Vec::new();
        for (id, stream) in &mut self.streams {
            if stream.presence.is_gone(stream.frames_in.publishers(), now) {
                gone.push(*id);
            }
        }
        if !gone.is_empty() {
            // Take what the departed publishers left in the queues first.
            let _ = self.drain();
            for id in gone {
                self.end_stream(id);
            }
        }
        self.counters.collectors = self.streams.len();
    }

    fn subscribe(&self, id: u32) -> Result<Stream, IngestError> {
        Ok(Stream {
            frames_in: FrameSubscriber::open(&self.node, id, &self.config)?,
            open: None,
            expect: Expect::Any,
            presence: PublisherPresence::new(Instant::now()),
            frames: 0,
            invalid: 0,
            // Not known until an episode's first step is seen.
            episode_return: f64::NAN,
        })
    }

    fn status(&mut self, state: &'static str) -> ReplayStatus {
        let now = Instant::now();
        let (frames_per_s, gbps) = self.rate.tick(self.counters.frames, now);
        let counters = self.store.counters();
        let live_frames = counters.live_frames;
        let total = self.store.total_slots();
        ReplayStatus {
            state,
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
