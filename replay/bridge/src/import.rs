//! The replay machine's bridge: admits exports, publishes their frames into the replay's
//! iceoryx2 services (one copy, into a loaned sample) and serves the learner's weights.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use sacnav_shared::{
    Config, FramePublisher, PublishError, RateMeter, RunDir, RunIpc, RunIpcError, WeightsSubscriber,
};
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::pubsub::Subscriber;
use zenoh::query::{Query, Queryable};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use crate::bridge_keys::{BridgeKeys, NameError};
use crate::bridge_session::{LinkSecurity, Role, SessionError, open_session};
use crate::bridge_status::{ImportStatus, write_status};
use crate::id_range::IdRange;
use crate::registration::{RegisterAnswer, RegisterError, Registration};
use crate::registry::Registry;
use crate::wire::{split_frame, weights_message};
use crate::worker::Worker;

/// Frames zenoh may hold for the import before its receiving side waits (and with it the
/// TCP connection and the export): about 2.3 MB of the default layout.
const FRAME_QUEUE: usize = 64;
/// Frames passed on between two looks at registrations and exports.
const FRAMES_PER_TURN: usize = 256;
/// The longest wait for a frame before the import looks at registrations again.
const FRAME_WAIT: Duration = Duration::from_millis(20);
/// How long frames of an export that is gone are still passed on (those already on their way).
const LEAVE_GRACE: Duration = Duration::from_secs(1);
/// How long the start-up query for the exports' liveliness tokens waits.
const TOKENS_TIMEOUT: Duration = Duration::from_secs(2);
/// Refused frames of each kind described in the log before going quiet.
const LOGGED_PER_KIND: u64 = 5;

/// Why the import stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The run name cannot be used.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The zenoh session could not be opened.
    #[error(transparent)]
    Session(#[from] SessionError),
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
    /// A collector's frames could not be published into the replay.
    #[error("publishing collector {id}'s frames into the replay")]
    Publish {
        /// The collector.
        id: u32,
        /// Why.
        #[source]
        source: PublishError,
    },
}

fn zenoh_error(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> ImportError {
    let what = what.into();
    move |e| ImportError::Zenoh {
        what,
        reason: e.to_string(),
    }
}

/// What an import needs to start.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// The replay's run directory.
    pub dir: PathBuf,
    /// The replay's config.
    pub config: Config,
    /// Endpoints to listen on, `tls/ADDR:PORT` (`tcp/ADDR:PORT` with plain TCP).
    pub listen: Vec<String>,
    /// How the links are secured: mutual TLS with the run's certificates, or plain TCP.
    pub security: LinkSecurity,
    /// The run's name, the same on both sides.
    pub run: String,
}

/// The newest weights message (header and record) and its version.
type NewestWeights = Arc<Mutex<Option<(u64, Arc<Vec<u8>>)>>>;

/// A running import.
pub struct Import {
    opts: ImportOptions,
    keys: BridgeKeys,
    _session: Session,
    node: Node<ipc::Service>,
    run: RunIpc,
    frames: Subscriber<FifoChannelHandler<Sample>>,
    registrations: Queryable<FifoChannelHandler<Query>>,
    tokens: Subscriber<FifoChannelHandler<Sample>>,
    _weights_queryable: Queryable<()>,
    registry: Registry,
    leaving: VecDeque<(String, IdRange, Instant)>,
    publishers: BTreeMap<u32, FramePublisher>,
    status: ImportStatus,
    started: Instant,
    rate: RateMeter,
    newest: NewestWeights,
    served: Arc<AtomicU64>,
    _weights_worker: Worker,
}

impl std::fmt::Debug for Import {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Import")
            .field("exports", &self.registry)
            .field("frames", &self.status.frames)
            .finish()
    }
}

impl Import {
    /// Listens, learns which exports are connected already (after a restart), and serves
    /// registrations, frames and weights from then on.
    pub fn start(opts: ImportOptions) -> Result<Self, ImportError> {
        let keys = BridgeKeys::new(&opts.run)?;
        let session = open_session(Role::Listen, &opts.listen, &opts.security)?;
        let run = RunIpc::for_dir(&opts.dir)?;
        let node = run.node("bridge-import")?;
        RunIpc::cleanup_dead_nodes(&node);
        let started = Instant::now();

        // Tokens first: an export admitted before a restart of this import carries on.
        let tokens = session
            .liveliness()
            .declare_subscriber(keys.all_exports())
            .with(FifoChannel::new(256))
            .wait()
            .map_err(zenoh_error("the exports' liveliness subscriber"))?;
        let mut registry = Registry::new();
        let replies = session
            .liveliness()
            .get(keys.all_exports())
            .timeout(TOKENS_TIMEOUT)
            .wait()
            .map_err(zenoh_error("the exports' liveliness query"))?;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result()
                && let Some((name, ids)) = keys.export_of_token(sample.key_expr().as_str())
            {
                token_up(&mut registry, &name, ids, started);
            }
        }
        let registrations = session
            .declare_queryable(keys.register())
            .with(FifoChannel::new(64))
            .wait()
            .map_err(zenoh_error("the registration queryable"))?;

        let newest: NewestWeights = Arc::new(Mutex::new(None));
        let served = Arc::new(AtomicU64::new(0));
        let weights_queryable = {
            let newest = Arc::clone(&newest);
            let served = Arc::clone(&served);
            session
                .declare_queryable(keys.weights())
                .callback(move |query| serve_weights(&query, &newest, &served))
                .wait()
                .map_err(zenoh_error("the weights queryable"))?
        };
        let weights_worker = spawn_weights(run.clone(), Arc::clone(&newest));
        // Frames last: an export sees the import (and sends) only once all else is ready.
        let frames = session
            .declare_subscriber(keys.all_frames())
            .with(FifoChannel::new(FRAME_QUEUE))
            .wait()
            .map_err(zenoh_error("the frames subscriber"))?;
        let rate = RateMeter::new(started, opts.config.layout.frame_bytes());
        Ok(Self {
            status: ImportStatus {
                state: "running",
                pid: std::process::id(),
                ..ImportStatus::default()
            },
            opts,
            keys,
            _session: session,
            node,
            run,
            frames,
            registrations,
            tokens,
            _weights_queryable: weights_queryable,
            registry,
            leaving: VecDeque::new(),
            publishers: BTreeMap::new(),
            started,
            rate,
            newest,
            served,
            _weights_worker: weights_worker,
        })
    }

    /// Passes frames on until `stop` is set, writing its status every status period.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<(), ImportError> {
        let interval = self.opts.config.replay.status_interval();
        let status_path = RunDir::new(&self.opts.dir).bridge_import_json();
        let mut next_tick = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= next_tick {
                RunIpc::cleanup_dead_nodes(&self.node);
                self.registry.expire(now);
                let status = self.status("running");
                write_status(&status_path, &status);
                next_tick = now + interval;
            }
            self.control(now);
            let wait = next_tick
                .saturating_duration_since(Instant::now())
                .min(FRAME_WAIT);
            let first = match self.frames.recv_timeout(wait) {
                Ok(f) => f,
                Err(e) => {
                    return Err(ImportError::Zenoh {
                        what: "receiving frames".into(),
                        reason: e.to_string(),
                    });
                }
            };
            let mut next = first;
            let mut n = 0;
            while let Some(sample) = next {
                if !self.pass_on(&sample, stop)? {
                    break;
                }
                n += 1;
                if n >= FRAMES_PER_TURN {
                    break;
                }
                next = self.frames.try_recv().ok().flatten();
            }
        }
        let status = self.status("stopped");
        write_status(&status_path, &status);
        Ok(())
    }

    /// Frames published into the replay so far.
    pub fn frames(&self) -> u64 {
        self.status.frames
    }

    /// Answers registrations and follows exports coming and going.
    fn control(&mut self, now: Instant) {
        while let Ok(Some(query)) = self.registrations.try_recv() {
            let answer = self.admit(&query, now);
            match &answer {
                Ok(()) => {}
                Err(e) => {
                    self.status.registrations_refused += 1;
                    tracing::warn!("refused an export: {e}");
                }
            }
            let json = serde_json::to_vec(&answer).unwrap_or_default();
            if let Err(e) = query.reply(query.key_expr().clone(), json).wait() {
                tracing::warn!("answering a registration: {e}");
            }
        }
        while let Ok(Some(sample)) = self.tokens.try_recv() {
            let Some((name, ids)) = self.keys.export_of_token(sample.key_expr().as_str()) else {
                continue;
            };
            match sample.kind() {
                SampleKind::Put => token_up(&mut self.registry, &name, ids, now),
                SampleKind::Delete => {
                    tracing::warn!("export {name:?} (ids {ids}) is gone");
                    self.leaving.push_back((name, ids, now + LEAVE_GRACE));
                }
            }
        }
        while let Some((_, _, due)) = self.leaving.front()
            && *due <= now
        {
            let Some((name, ids, _)) = self.leaving.pop_front() else {
                break;
            };
            self.registry.token_down(&name, ids);
        }
        // A collector no export carries any more: its stream in the replay ends.
        let registry = &self.registry;
        self.publishers
            .retain(|id, _| registry.owner_of(*id).is_some());
    }

    /// Checks a registration against the replay's layout, its local collectors and the
    /// other exports.
    fn admit(&mut self, query: &Query, now: Instant) -> RegisterAnswer {
        let reg: Registration = query
            .payload()
            .ok_or_else(|| RegisterError::Malformed("no payload".into()))
            .and_then(|p| {
                serde_json::from_slice(&p.to_bytes())
                    .map_err(|e| RegisterError::Malformed(e.to_string()))
            })?;
        let ours = self.opts.config.layout.hash();
        if reg.layout_hash != ours {
            return Err(RegisterError::Layout {
                theirs: reg.layout_hash,
                ours,
            });
        }
        let local: Vec<u32> = self
            .run
            .collector_ids()
            .into_iter()
            .filter(|id| !self.publishers.contains_key(id) && self.registry.owner_of(*id).is_none())
            .collect();
        for &id in &local {
            if reg.ids.contains(id)
                && RunIpc::frames_service(&self.node, id, &self.opts.config)
                    .is_ok_and(|s| s.dynamic_config().number_of_publishers() > 0)
            {
                return Err(RegisterError::LocalCollector { id, ids: reg.ids });
            }
        }
        let others: u64 = self
            .registry
            .entries()
            .iter()
            .filter(|e| e.name != reg.name || e.ids != reg.ids)
            .map(|e| u64::from(e.ids.len()))
            .sum();
        let total = others + u64::from(reg.ids.len()) + local.len() as u64;
        let max = self.opts.config.replay.max_collectors;
        if total > u64::from(max) {
            return Err(RegisterError::TooMany {
                ids: reg.ids,
                total,
                max,
            });
        }
        self.registry.admit(&reg, now)?;
        tracing::info!(
            "admitted export {:?} with collector ids {}",
            reg.name,
            reg.ids
        );
        Ok(())
    }

    /// Publishes one received frame into the replay's service of its collector; false when
    /// stopped while the replay was not taking it.
    fn pass_on(&mut self, sample: &Sample, stop: &AtomicBool) -> Result<bool, ImportError> {
        let Some(id) = self.keys.collector_id_of(sample.key_expr().as_str()) else {
            self.refuse("key", || format!("a frame on {}", sample.key_expr()));
            return Ok(true);
        };
        if sample.kind() == SampleKind::Delete {
            // The export says the collector is gone: its stream in the replay ends (the
            // replay commits the unroll it was writing), as when a local collector exits.
            self.publishers.remove(&id);
            return Ok(true);
        }
        if self.registry.owner_of(id).is_none() {
            // Its export's token may have come in just behind the frame (after a restart of
            // this import the tokens arrive as the exports reconnect): look again first.
            self.control(Instant::now());
        }
        if self.registry.owner_of(id).is_none() {
            self.refuse("unregistered", || {
                format!("collector {id}'s frame: no admitted export carries that id")
            });
            return Ok(true);
        }
        let bytes = sample.payload().to_bytes();
        let (header, body) = match split_frame(&bytes, self.opts.config.layout.frame_bytes()) {
            Ok(f) => f,
            Err(e) => {
                self.refuse("length", || format!("collector {id}: {e}"));
                return Ok(true);
            }
        };
        let publisher = match self.publishers.entry(id) {
            std::collections::btree_map::Entry::Occupied(p) => p.into_mut(),
            std::collections::btree_map::Entry::Vacant(v) => v.insert(
                FramePublisher::connect(&self.run, &self.opts.config, id)
                    .map_err(|source| ImportError::Publish { id, source })?,
            ),
        };
        let delivered = publisher
            .publish(stop, |h, b| {
                *h = header;
                b.copy_from_slice(body);
            })
            .map_err(|source| ImportError::Publish { id, source })?;
        if delivered {
            self.status.frames += 1;
            self.status.bytes += bytes.len() as u64;
        }
        Ok(delivered)
    }

    fn refuse(&mut self, reason: &'static str, detail: impl FnOnce() -> String) {
        let n = self.status.refused.entry(reason).or_default();
        *n += 1;
        if *n <= LOGGED_PER_KIND {
            tracing::warn!("not passed on ({reason}): {}", detail());
        }
    }

    fn status(&mut self, state: &'static str) -> ImportStatus {
        let now = Instant::now();
        let (frames_per_s, gbps) = self.rate.tick(self.status.frames, now);
        let version = self
            .newest
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
            .map(|(v, _)| *v);
        self.status = ImportStatus {
            state,
            uptime_s: now.duration_since(self.started).as_secs_f64(),
            frames_per_s,
            gbps,
            exports: self.registry.entries(),
            collectors: self.publishers.keys().copied().collect(),
            weights_version: version,
            weights_served: self.served.load(Ordering::Relaxed),
            ..std::mem::take(&mut self.status)
        };
        self.status.clone()
    }
}

/// Admits export `name`'s token for `ids`, seen at `now`, and says whether it is carried.
fn token_up(registry: &mut Registry, name: &str, ids: IdRange, now: Instant) {
    match registry.token_up(name, ids, now) {
        Ok(()) => tracing::info!("export {name:?} (ids {ids}) is connected"),
        Err(e) => tracing::warn!("not carrying export {name:?}: {e}"),
    }
}

/// Answers an export's weights query with the newest blob, unless it has that version
/// already (`?after=V`).
fn serve_weights(query: &Query, newest: &NewestWeights, served: &AtomicU64) {
    let after: Option<u64> = query.parameters().get("after").and_then(|v| v.parse().ok());
    let newest = newest
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .clone();
    if let Some((version, message)) = newest
        && after != Some(version)
        && query
            .reply(query.key_expr().clone(), message.as_slice())
            .wait()
            .is_ok()
    {
        served.fetch_add(1, Ordering::Relaxed);
    }
}

/// The thread that takes the learner's newest weights from the replay machine's weights
/// service.
fn spawn_weights(run: RunIpc, newest: NewestWeights) -> Worker {
    Worker::spawn(move |stop| {
        let mut subscriber: Option<WeightsSubscriber> = None;
        let mut failed_logged = false;
        while !stop.load(Ordering::Relaxed) {
            if subscriber.is_none() {
                match WeightsSubscriber::connect(&run, "bridge-import-weights", 0) {
                    Ok(s) => subscriber = Some(s),
                    Err(e) => {
                        if !failed_logged {
                            tracing::warn!("weights subscriber: {e}");
                            failed_logged = true;
                        }
                    }
                }
            }
            if let Some((header, record)) = subscriber.as_mut().and_then(|s| s.newest_sealed()) {
                let message = Arc::new(weights_message(&header, &record));
                *newest.lock().unwrap_or_else(PoisonError::into_inner) =
                    Some((header.version, message));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    })
}
