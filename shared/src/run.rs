//! Naming and isolation of one run's iceoryx2 resources.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::event_id::EventId;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::service::service_name::ServiceNameError;

use crate::config::Config;
use crate::header::FrameHeader;
use crate::weights_header::WeightsHeader;

/// Where iceoryx2 keeps its shared-memory segments.
const SHM_DIR: &str = "/dev/shm";
/// Prefix of every frame service name; the collector id follows.
const FRAMES_PREFIX: &str = "sacnav/frames/";
/// Service name of the learner's policy weights.
const WEIGHTS_SERVICE: &str = "sacnav/weights";
/// Alignment of frame payloads in shared memory (cache lines; streaming stores need 16).
const FRAME_ALIGNMENT: usize = 64;
/// Name of the event service collectors notify after each frame.
const WAKE_SERVICE: &str = "sacnav/wake";
/// The shortest wait for a wake-up (see [`RunIpc::wake_wait`]).
const MIN_WAKE_WAIT: Duration = Duration::from_millis(1);

/// A failure to set up a run's iceoryx2 resources.
#[derive(Debug, thiserror::Error)]
pub enum RunIpcError {
    /// The run directory cannot be resolved.
    #[error("run directory {dir}: {source}")]
    Dir {
        /// The directory.
        dir: String,
        /// Why.
        source: std::io::Error,
    },
    /// iceoryx2 refused a name (of the prefix or a node).
    #[error("iceoryx2 refused the name {name:?}")]
    Name {
        /// The name.
        name: String,
        /// iceoryx2's error.
        #[source]
        source: SemanticStringError,
    },
    /// iceoryx2 refused a service name.
    #[error("iceoryx2 refused the service name {name:?}")]
    ServiceName {
        /// The name.
        name: String,
        /// iceoryx2's error.
        #[source]
        source: ServiceNameError,
    },
    /// iceoryx2 refused the payload alignment.
    #[error("iceoryx2 refused a payload alignment of {0} bytes")]
    Alignment(usize),
    /// A node could not be created.
    #[error("iceoryx2: creating node {name}")]
    Node {
        /// The node's name.
        name: String,
        /// iceoryx2's error.
        #[source]
        source: NodeCreationFailure,
    },
    /// A publish-subscribe service could not be opened or created.
    #[error("iceoryx2: opening service {name}")]
    Service {
        /// The service's name.
        name: String,
        /// iceoryx2's error.
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The wake-up event service could not be opened or created.
    #[error("iceoryx2: opening event service {name}")]
    Event {
        /// The service's name.
        name: String,
        /// iceoryx2's error.
        #[source]
        source: EventOpenOrCreateError,
    },
}

fn service_name(name: &str) -> Result<ServiceName, RunIpcError> {
    ServiceName::new(name).map_err(|source| RunIpcError::ServiceName {
        name: name.to_string(),
        source,
    })
}

/// The frame service type: a [`FrameHeader`] user header and the body as a byte slice.
pub type FrameService = publish_subscribe::PortFactory<ipc::Service, [u8], FrameHeader>;
/// The wake-up event service type.
pub type WakeService = event::PortFactory<ipc::Service>;
/// The policy-weights service type.
pub type WeightsService = publish_subscribe::PortFactory<ipc::Service, [u8], WeightsHeader>;

/// The iceoryx2 setup of one run, keyed by its run directory.
///
/// Every file iceoryx2 creates for the run starts with [`RunIpc::prefix`], so runs in different
/// directories never see each other and leftovers of a run can be found and removed.
#[derive(Debug, Clone)]
pub struct RunIpc {
    prefix: String,
    config: iceoryx2::config::Config,
}

impl RunIpc {
    /// The setup for the run in `dir` (which must exist).
    pub fn for_dir(dir: &Path) -> Result<Self, RunIpcError> {
        let canonical = dir.canonicalize().map_err(|source| RunIpcError::Dir {
            dir: dir.display().to_string(),
            source,
        })?;
        Self::for_canonical_dir(&canonical)
    }

    /// The setup for the run whose directory had the absolute, canonical path `canonical`
    /// (which need not exist any more, e.g. to clean up after it).
    pub fn for_canonical_dir(canonical: &Path) -> Result<Self, RunIpcError> {
        let hash = crate::run_dir::RunDir::hash_of(canonical);
        let prefix = format!("snv{:012x}_", hash & 0xFFFF_FFFF_FFFF);
        let mut config = iceoryx2::config::Config::default();
        config.global.prefix =
            FileName::new(prefix.as_bytes()).map_err(|source| RunIpcError::Name {
                name: prefix.clone(),
                source,
            })?;
        Ok(Self { prefix, config })
    }

    /// The file-name prefix of this run's iceoryx2 resources.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The iceoryx2 config of this run.
    pub fn config(&self) -> &iceoryx2::config::Config {
        &self.config
    }

    /// A node of this run named `name`. SIGINT/SIGTERM are left to the caller.
    pub fn node(&self, name: &str) -> Result<Node<ipc::Service>, RunIpcError> {
        let node_name = NodeName::new(name).map_err(|source| RunIpcError::Name {
            name: name.to_string(),
            source,
        })?;
        let node = NodeBuilder::new()
            .config(&self.config)
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|source| RunIpcError::Node {
                name: name.to_string(),
                source,
            })?;
        self.make_owner_only();
        Ok(node)
    }

    /// Takes group and other access from this user's shared-memory files of the run: iceoryx2
    /// makes its node-id counter (`…global_mgmt`) writable by everyone; everything else it
    /// makes is already `0600`. Best effort: a file that vanishes meanwhile is skipped.
    fn make_owner_only(&self) {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
            return;
        };
        let me = rustix::process::geteuid().as_raw();
        for entry in entries.flatten() {
            if !entry
                .file_name()
                .to_string_lossy()
                .starts_with(&self.prefix)
            {
                continue;
            }
            let Ok(meta) = entry.metadata() else {
                continue;
            };
            if meta.is_file() && meta.uid() == me && meta.mode() & 0o077 != 0 {
                let mode = meta.mode() & 0o700;
                let _ =
                    std::fs::set_permissions(entry.path(), std::fs::Permissions::from_mode(mode));
            }
        }
    }

    /// The service name of collector `id`'s frames.
    pub fn frames_service_name(id: u32) -> String {
        format!("{FRAMES_PREFIX}{id}")
    }

    /// The collector id of a frame service name, if it is one.
    pub fn collector_id_of(service_name: &str) -> Option<u32> {
        service_name.strip_prefix(FRAMES_PREFIX)?.parse().ok()
    }

    /// The ids of the collectors whose frame services exist in this run now (live or not yet
    /// cleaned up), in no particular order.
    pub fn collector_ids(&self) -> Vec<u32> {
        let mut found = Vec::new();
        // A listing that fails part way leaves what it found: the next discovery tries again.
        let _ = ipc::Service::list(&self.config, |details| {
            if let Some(id) = Self::collector_id_of(details.static_details.name().as_str()) {
                found.push(id);
            }
            CallbackProgression::Continue
        });
        found
    }

    /// Opens (or creates) collector `id`'s frame service with the run's settings; publisher and
    /// subscriber sides must use this same call so the services agree.
    pub fn frames_service(
        node: &Node<ipc::Service>,
        id: u32,
        config: &Config,
    ) -> Result<FrameService, RunIpcError> {
        let name = Self::frames_service_name(id);
        let service_name = service_name(&name)?;
        let buffer = config.replay.subscriber_buffer as usize;
        node.service_builder(&service_name)
            .publish_subscribe::<[u8]>()
            .user_header::<FrameHeader>()
            .payload_alignment(
                Alignment::new(FRAME_ALIGNMENT).ok_or(RunIpcError::Alignment(FRAME_ALIGNMENT))?,
            )
            .enable_safe_overflow(false)
            .history_size(0)
            .subscriber_max_buffer_size(buffer)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(4)
            .max_subscribers(4)
            .max_nodes(12)
            .open_or_create()
            .map_err(|source| RunIpcError::Service { name, source })
    }

    /// Opens (or creates) the run's policy-weights service: one publisher (the learner), a
    /// history of one blob so a collector that attaches later gets the newest, and safe
    /// overflow on (an older blob is worth nothing once a newer one exists).
    pub fn weights_service(node: &Node<ipc::Service>) -> Result<WeightsService, RunIpcError> {
        let service_name = service_name(WEIGHTS_SERVICE)?;
        node.service_builder(&service_name)
            .publish_subscribe::<[u8]>()
            .user_header::<WeightsHeader>()
            .enable_safe_overflow(true)
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .subscriber_max_borrowed_samples(1)
            .max_publishers(2)
            .max_subscribers(256)
            .max_nodes(260)
            .open_or_create()
            .map_err(|source| RunIpcError::Service {
                name: WEIGHTS_SERVICE.to_string(),
                source,
            })
    }

    /// Opens (or creates) the run's wake-up event service.
    pub fn wake_service(
        node: &Node<ipc::Service>,
        config: &Config,
    ) -> Result<WakeService, RunIpcError> {
        let service_name = service_name(WAKE_SERVICE)?;
        let ports = 2 * config.replay.max_collectors as usize + 8;
        node.service_builder(&service_name)
            .event()
            .max_notifiers(ports)
            .max_listeners(4)
            .max_nodes(ports + 4)
            .open_or_create()
            .map_err(|source| RunIpcError::Event {
                name: WAKE_SERVICE.to_string(),
                source,
            })
    }

    /// How long a frame listener may sleep on its wake-up event before `next_tick`: until
    /// then, but at most `interval`, and at least a millisecond. iceoryx2 waits on a socket
    /// whose receive timeout of zero (or of under a microsecond, rounded down) means no
    /// timeout at all, and with every collector blocked nothing would wake the listener again.
    pub fn wake_wait(next_tick: Instant, interval: Duration) -> Duration {
        next_tick
            .saturating_duration_since(Instant::now())
            .clamp(MIN_WAKE_WAIT, interval.max(MIN_WAKE_WAIT))
    }

    /// The event id collectors send after a frame.
    pub fn frame_event() -> EventId {
        EventId::new(1)
    }

    /// Removes the resources of this run's dead nodes (crashed processes).
    pub fn cleanup_dead_nodes(node: &Node<ipc::Service>) -> u64 {
        let state = node.try_cleanup_dead_nodes();
        state.cleanups
    }

    /// Files iceoryx2 left for this run: shared memory and its state directory entries.
    pub fn leftover_files(&self) -> Vec<PathBuf> {
        let mut found = Vec::new();
        let root = PathBuf::from(self.config.global.root_path().to_string());
        let mut dirs = vec![PathBuf::from(SHM_DIR), root];
        while let Some(dir) = dirs.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                let name = entry.file_name();
                if name.to_string_lossy().starts_with(&self.prefix) {
                    found.push(path);
                } else if path.is_dir() && !path.starts_with(SHM_DIR) {
                    dirs.push(path);
                }
            }
        }
        found.sort();
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wake_wait_is_never_zero_and_never_past_the_interval() {
        let interval = Duration::from_millis(50);
        let past = Instant::now();
        std::thread::sleep(Duration::from_millis(2));
        assert_eq!(RunIpc::wake_wait(past, interval), MIN_WAKE_WAIT);
        let far = Instant::now() + Duration::from_secs(10);
        assert_eq!(RunIpc::wake_wait(far, interval), interval);
        // A zero interval still waits a millisecond.
        assert_eq!(RunIpc::wake_wait(far, Duration::ZERO), MIN_WAKE_WAIT);
    }
}
