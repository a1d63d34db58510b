//! The collector machine's bridge: takes the local collectors' frames from iceoryx2 as the
//! replay would and puts them on zenoh; passes the learner's weights back to them.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sacnav_shared::{Config, FanIn, RunDir, RunIpc, WeightsPublisher};
use zenoh::liveliness::LivelinessToken;
use zenoh::{Session, Wait};

use crate::bridge_keys::{BridgeKeys, check_name};
use crate::bridge_session::{LinkSecurity, Role, open_session};
use crate::bridge_status::{ExportStatus, write_status};
use crate::export_error::{ExportError, zenoh_error};
use crate::export_sink::ExportSink;
use crate::id_range::IdRange;
use crate::registration::{RegisterAnswer, RegisterError, Registration};
use crate::weights_counters::WeightsCounters;
use crate::wire::split_weights;
use crate::worker::Worker;

/// How long one registration query waits for the import's answer.
const REGISTER_TIMEOUT: Duration = Duration::from_secs(2);
/// How often the export asks the import for newer weights.
const WEIGHTS_POLL: Duration = Duration::from_millis(250);

/// What an export needs to start.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// The collector machine's run directory (its own iceoryx2 domain).
    pub dir: PathBuf,
    /// The run's config: the layout must be the replay's.
    pub config: Config,
    /// The import's endpoints, `tls/HOST:PORT` (`tcp/HOST:PORT` with plain TCP).
    pub connect: Vec<String>,
    /// How the links are secured: mutual TLS with the run's certificates, or plain TCP.
    pub security: LinkSecurity,
    /// The collector ids it carries.
    pub ids: IdRange,
    /// The run's name, the same on both sides.
    pub run: String,
    /// This export's name (unique among the run's exports).
    pub name: String,
}

/// A running export.
pub struct Export {
    opts: ExportOptions,
    _token: LivelinessToken,
    fan_in: FanIn,
    sink: ExportSink,
    _weights_worker: Worker,
}

impl std::fmt::Debug for Export {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Export")
            .field("ids", &self.opts.ids)
            .field("collectors", &self.sink.collectors())
            .field("frames", &self.sink.frames())
            .finish()
    }
}

impl Export {
    /// Connects to the import and waits until it admits this export's ids (writing a
    /// `waiting` status meanwhile), then joins the local run's iceoryx2 services.
    pub fn start(opts: ExportOptions, stop: &AtomicBool) -> Result<Self, ExportError> {
        let keys = BridgeKeys::new(&opts.run)?;
        check_name("export name", &opts.name)?;
        let session = open_session(Role::Connect, &opts.connect, &opts.security)?;
        let started = Instant::now();
        let status_path = RunDir::new(&opts.dir).bridge_export_json();
        let waiting = ExportStatus {
            state: "waiting".into(),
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
        let fan_in = FanIn::new("bridge-export", run.clone(), opts.config.clone())?;
        let weights = Arc::new(WeightsCounters::default());
        let weights_worker = spawn_weights(
            session.clone(),
            keys.weights(),
            run.clone(),
            Arc::clone(&weights),
        );
        let frame_bytes = opts.config.layout.frame_bytes();
        let sink = ExportSink::new(session, keys, opts.ids, started, frame_bytes, weights);
        Ok(Self {
            sink,
            opts,
            _token: token,
            fan_in,
            _weights_worker: weights_worker,
        })
    }

    /// Passes frames on until `stop` is set, writing its status every status period.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<(), ExportError> {
        let status_path = RunDir::new(&self.opts.dir).bridge_export_json();
        // What the collectors already handed over is passed on before it returns.
        self.fan_in.run(&mut self.sink, stop, |sink, _| {
            write_status(&status_path, &sink.status("running"));
            Ok(())
        })?;
        let status = self.sink.status("stopped");
        write_status(&status_path, &status);
        Ok(())
    }

    /// Frames passed to zenoh so far.
    pub fn frames(&self) -> u64 {
        self.sink.frames()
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
                tracing::info!(
                    "the import admitted {:?} with collector ids {}",
                    opts.name,
                    opts.ids
                );
                return Ok(());
            }
            Some(Err(e)) if e.is_transient() => {
                std::thread::sleep(Duration::from_millis(250));
            }
            Some(Err(e)) => return Err(ExportError::Refused(e)),
            None => {
                if !said_waiting {
                    tracing::info!(
                        "waiting for the import at {:?} (run {:?})",
                        opts.connect,
                        opts.run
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
                                    tracing::warn!("weights publisher: {e}");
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
                            Err(e) => tracing::warn!("passing weights on: {e}"),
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
