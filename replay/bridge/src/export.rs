//! The collector machine's bridge: takes the local collectors' frames from iceoryx2 as the
//! replay would and puts them on zenoh; passes the learner's weights back to them.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::prelude::*;
use sacnav_shared::{
    Config, FrameHeader, FrameSubscribeError, FrameSubscriber, PublisherPresence, RateMeter,
    RunDir, RunIpc, RunIpcError, WakeService, WeightsPublisher,
};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

use crate::bridge_keys::{BridgeKeys, NameError, check_name};
use crate::bridge_session::{Role, SessionError, open_session};
use crate::bridge_status::{ExportStatus, write_status};
use crate::id_range::IdRange;
use crate::registration::{RegisterAnswer, RegisterError, Registration};
use crate::wire::{frame_message, split_weights};
use crate::worker::Worker;

/// Frames taken from one collector before the others get a turn.
const BATCH_PER_STREAM: usize = 64;
/// How long one registration query waits for the import's answer.
const REGISTER_TIMEOUT: Duration = Duration::from_secs(2);
/// How often the export asks the import for newer weights.
const WEIGHTS_POLL: Duration = Duration::from_millis(250);

/// Why the export stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A run or export name cannot be used.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The zenoh session could not be opened.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The import refused this export.
    #[error("the import refused this export: {0}")]
    Refused(#[source] RegisterError),
    /// A zenoh declaration failed.
    #[error("zenoh: {what}: {reason}")]
    Zenoh {
        /// What was declared.
        what: String,
        /// zenoh's message.
        reason: String,
    },
    /// iceoryx2 setup failed.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The wake-up listener could not be created.
    #[error("iceoryx2: creating the wake-up listener")]
    Listener(#[source] ListenerCreateError),
    /// A collector's frames could not be subscribed to.
    #[error(transparent)]
    Subscribe(#[from] FrameSubscribeError),
    /// Stopped before the import admitted the export.
    #[error("stopped before the import answered")]
    Stopped,
}

fn zenoh_error(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> ExportError {
    let what = what.into();
    move |e| ExportError::Zenoh {
        what,
        reason: e.to_string(),
    }
}

/// What an export needs to start.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// The collector machine's run directory (its own iceoryx2 domain).
    pub dir: PathBuf,
    /// The run's config: the layout must be the replay's.
    pub config: Config,
    /// The import's endpoints, `tcp/HOST:PORT`.
    pub connect: Vec<String>,
    /// The collector ids it carries.
    pub ids: IdRange,
    /// The run's name, the same on both sides.
    pub run: String,
    /// This export's name (unique among the run's exports).
    pub name: String,
}

struct Stream {
    frames_in: FrameSubscriber,
    out: Publisher<'static>,
    presence: PublisherPresence,
}

#[derive(Debug, Default)]
struct WeightsCounters {
    forwarded: AtomicU64,
    refused: AtomicU64,
    /// Newest version passed on, plus one (0: none yet).
    version: AtomicU64,
}

/// A running export.
pub struct Export {
    opts: ExportOptions,
    keys: BridgeKeys,
    session: Session,
    _token: LivelinessToken,
    node: Node<ipc::Service>,
    run: RunIpc,
    listener: Listener<ipc::Service>,
    _wake: WakeService,
    streams: BTreeMap<u32, Stream>,
    outside: Vec<u32>,
    status: ExportStatus,
    started: Instant,
    rate: RateMeter,
    weights: Arc<WeightsCounters>,
    _weights_worker: Worker,
}

impl std::fmt::Debug for Export {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Export")
            .field("ids", &self.opts.ids)
            .field("streams", &self.streams.len())
            .field("frames", &self.status.frames)
            .finish()
    }
}

impl Export {
    /// Connects to the import and waits until it admits this export's ids (writing a
    /// `waiting` status meanwhile), then joins the local run's iceoryx2 services.
    pub fn start(opts: ExportOptions, stop: &AtomicBool) -> Result<Self, ExportError> {
        let keys = BridgeKeys::new(&opts.run)?;
        check_name("export name", &opts.name)?;
        let session = open_session(Role::Connect, &opts.connect)?;
        let started = Instant::now();
        let status_path = RunDir::new(&opts.dir).bridge_export_json();
        let waiting = ExportStatus {
            state: "waiting",
            pid: std::process::id(),
            ids: opts.ids.to_string(),
            ..ExportStatus::default()
        };
        write_status(&status_path, &waiting);
        register(&session, &keys, &opts, stop)?;
        let token = session
            .liveliness()
            .declare_token(keys.export_token(&opts.name, opts.ids))
            .wait()
            .map_err(zenoh_error("the export's liveliness token"))?;
        let run = RunIpc::for_dir(&opts.dir)?;
        let node = run.node("bridge-export")?;
        RunIpc::cleanup_dead_nodes(&node);
        let wake = RunIpc::wake_service(&node, &opts.config)?;
        let listener = wake
            .listener_builder()
            .create()
            .map_err(ExportError::Listener)?;
        let weights = Arc::new(WeightsCounters::default());
        let weights_worker = spawn_weights(
            session.clone(),
            keys.weights(),
            run.clone(),
            Arc::clone(&weights),
        );
        let rate = RateMeter::new(Instant::now(), opts.config.layout.frame_bytes());
        Ok(Self {
            status: ExportStatus {
                state: "running",
                pid: std::process::id(),
                ids: opts.ids.to_string(),
                ..ExportStatus::default()
            },
            opts,
            keys,
            session,
            _token: token,
            node,
            run,
            listener,
            _wake: wake,
            streams: BTreeMap::new(),
            outside: Vec::new(),
            started,
            rate,
            weights,
            _weights_worker: weights_worker,
        })
    }

    /// Passes frames on until `stop` is set, writing its status every status period.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<(), ExportError> {
        let interval = self.opts.config.replay.status_interval;
        let status_path = RunDir::new(&self.opts.dir).bridge_export_json();
        let mut next_tick = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= next_tick {
                self.discover()?;
                let status = self.status("running");
                write_status(&status_path, &status);
                next_tick = now + interval;
            }
            if self.drain()? == 0 {
                let wait = RunIpc::wake_wait(next_tick, interval);
                let _ = self.listener.timed_wait(|_| {}, wait);
            }
        }
        // What the collectors already handed over is passed on before stopping.
        self.drain()?;
        let status = self.status("stopped");
        write_status(&status_path, &status);
        Ok(())
    }

    /// Frames passed to zenoh so far.
    pub fn frames(&self) -> u64 {
        self.status.frames
    }

    /// Takes every queued frame of every stream whose frames the import subscribes to now;
    /// returns how many were passed on. A stream the import does not take is left queued, so
    /// its collector blocks instead of losing frames.
    fn drain(&mut self) -> Result<usize, ExportError> {
        let mut total = 0;
        loop {
            let mut round = 0;
            for (id, stream) in &mut self.streams {
                if !stream
                    .out
                    .matching_status()
                    .wait()
                    .is_ok_and(|m| m.matching())
                {
                    continue;
                }
                for _ in 0..BATCH_PER_STREAM {
                    let sample = match stream.frames_in.receive() {
                        Ok(Some(s)) => s,
                        Ok(None) => break,
                        Err(e) => {
                            eprintln!("bridge export: receive from collector {id} failed: {e}");
                            break;
                        }
                    };
                    let header: FrameHeader = *sample.user_header();
                    let message = frame_message(&header, sample.payload());
                    // The collector's sample goes back before zenoh sends the copy.
                    drop(sample);
                    let bytes = message.len() as u64;
                    if let Err(e) = stream.out.put(message).wait() {
                        // Only a closed session fails a blocking put: the frame is lost with
                        // the connection, and the replay ends the broken unroll.
                        eprintln!("bridge export: zenoh put for collector {id} failed: {e}");
                        break;
                    }
                    self.status.frames += 1;
                    self.status.bytes += bytes;
                    round += 1;
                }
            }
            total += round;
            if round == 0 {
                return Ok(total);
            }
        }
    }

    /// Subscribes to new local collectors in the range and forgets those that are gone.
    fn discover(&mut self) -> Result<(), ExportError> {
        RunIpc::cleanup_dead_nodes(&self.node);
        for id in self.run.collector_ids() {
            if self.streams.contains_key(&id) {
                continue;
            }
            if !self.opts.ids.contains(id) {
                if !self.outside.contains(&id) {
                    eprintln!(
                        "bridge export: collector {id} is outside this export's ids {}; its frames are not carried",
                        self.opts.ids
                    );
                    self.outside.push(id);
                }
                continue;
            }
            let frames_in = FrameSubscriber::open(&self.node, id, &self.opts.config)?;
            let out = self
                .session
                .declare_publisher(self.keys.frames(id))
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(zenoh_error(format!("the publisher of collector {id}")))?;
            self.streams.insert(
                id,
                Stream {
                    frames_in,
                    out,
                    presence: PublisherPresence::new(Instant::now()),
                },
            );
        }
        let now = Instant::now();
        let mut gone = Vec::new();
        for (id, stream) in &mut self.streams {
            if stream.presence.is_gone(stream.frames_in.publishers(), now) {
                gone.push(*id);
            }
        }
        if !gone.is_empty() {
            self.drain()?;
            for id in gone {
                if let Some(stream) = self.streams.remove(&id) {
                    // Tells the import the collector is gone, so that the replay ends its
                    // stream and commits the unroll it was writing, as for a local collector.
                    let _ = stream.out.delete().wait();
                }
            }
        }
        Ok(())
    }

    fn status(&mut self, state: &'static str) -> ExportStatus {
        let now = Instant::now();
        let (frames_per_s, gbps) = self.rate.tick(self.status.frames, now);
        let version = self.weights.version.load(Ordering::Relaxed);
        let connected = self.session.info().peers_zid().wait().next().is_some();
        self.status = ExportStatus {
            state,
            uptime_s: now.duration_since(self.started).as_secs_f64(),
            connected,
            frames_per_s,
            gbps,
            collectors: self.streams.keys().copied().collect(),
            outside_range: self.outside.clone(),
            weights_version: version.checked_sub(1),
            weights_forwarded: self.weights.forwarded.load(Ordering::Relaxed),
            weights_refused: self.weights.refused.load(Ordering::Relaxed),
            ..std::mem::take(&mut self.status)
        };
        self.status.clone()
    }
}

/// Asks the import to admit `opts.ids` until it answers (retrying while it is unreachable or
/// while a previous run of this export is still connected).
fn register(
    session: &Session,
    keys: &BridgeKeys,
    opts: &ExportOptions,
    stop: &AtomicBool,
) -> Result<(), ExportError> {
    let reg = Registration {
        name: opts.name.clone(),
        ids: opts.ids,
        layout_hash: opts.config.layout.hash(),
    };
    let payload = serde_json::to_vec(&reg).map_err(|e| ExportError::Zenoh {
        what: "encoding the registration".into(),
        reason: e.to_string(),
    })?;
    let mut said_waiting = false;
    while !stop.load(Ordering::Relaxed) {
        let replies = session
            .get(keys.register())
            .payload(payload.clone())
            .timeout(REGISTER_TIMEOUT)
            .wait()
            .map_err(zenoh_error("the registration query"))?;
        let mut answer: Option<RegisterAnswer> = None;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                answer = Some(
                    serde_json::from_slice(&sample.payload().to_bytes()).unwrap_or_else(|e| {
                        Err(RegisterError::Malformed(format!(
                            "the import's answer: {e}"
                        )))
                    }),
                );
            }
        }
        match answer {
            Some(Ok(())) => {
                eprintln!(
                    "bridge export: the import admitted {:?} with collector ids {}",
                    opts.name, opts.ids
                );
                return Ok(());
            }
            Some(Err(e)) if e.is_transient() => {
                std::thread::sleep(Duration::from_millis(250));
            }
            Some(Err(e)) => return Err(ExportError::Refused(e)),
            None => {
                if !said_waiting {
                    eprintln!(
                        "bridge export: waiting for the import at {:?} (run {:?})",
                        opts.connect, opts.run
                    );
                    said_waiting = true;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
    Err(ExportError::Stopped)
}

/// The thread that asks the import for newer weights and publishes them to the local
/// collectors (the weights service keeps the newest for collectors that attach later).
fn spawn_weights(
    session: Session,
    key: String,
    run: RunIpc,
    counters: Arc<WeightsCounters>,
) -> Worker {
    Worker::spawn(move |stop| {
        let mut publisher: Option<WeightsPublisher> = None;
        let mut have: Option<u64> = None;
        let mut failed_logged = false;
        while !stop.load(Ordering::Relaxed) {
            let selector = match have {
                Some(v) => format!("{key}?after={v}"),
                None => key.clone(),
            };
            if let Ok(replies) = session.get(selector).timeout(REGISTER_TIMEOUT).wait() {
                while let Ok(reply) = replies.recv() {
                    let Ok(sample) = reply.result() else {
                        continue;
                    };
                    let bytes = sample.payload().to_bytes();
                    let Ok((header, record)) = split_weights(&bytes) else {
                        counters.refused.fetch_add(1, Ordering::Relaxed);
                        continue;
                    };
                    if publisher.is_none() {
                        match WeightsPublisher::connect(&run, header.config_hash) {
                            Ok(p) => publisher = Some(p),
                            Err(e) => {
                                if !failed_logged {
                                    eprintln!("bridge export: weights publisher: {e}");
                                    failed_logged = true;
                                }
                                continue;
                            }
                        }
                    }
                    if let Some(p) = publisher.as_mut() {
                        match p.forward(&header, record) {
                            Ok(_) => {
                                have = Some(header.version);
                                counters.forwarded.fetch_add(1, Ordering::Relaxed);
                                counters
                                    .version
                                    .store(header.version + 1, Ordering::Relaxed);
                            }
                            Err(e) => eprintln!("bridge export: passing weights on: {e}"),
                        }
                    }
                }
            }
            if let Some(p) = &publisher {
                p.serve_late_subscribers();
            }
            let until = Instant::now() + WEIGHTS_POLL;
            while Instant::now() < until && !stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    })
}
