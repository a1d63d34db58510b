//! Every path of a run directory, in one place.
//!
//! ```text
//! DIR/
//!   config.toml            the effective config (written by the replay)
//!   layout.txt             the frame layout (written by the replay, checked by collectors)
//!   replay-status.json     the replay's status, rewritten every status interval
//!   replay-status.txt      the same as one line
//!   shards                 the shard directory, or a symlink to /dev/shm/sacnav-shards-<hash>
//!   learner/metrics.jsonl  the learner's metrics
//!   learner/checkpoints/   ckpt-<updates>/ (see CheckpointDir)
//!   logs/  pids/           the launcher's
//! ```

use std::path::{Path, PathBuf};

/// Where shared-memory shard directories live, and their name prefix.
const SHM_SHARDS_PREFIX: &str = "/dev/shm/sacnav-shards-";

/// The paths of one run directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// The run directory at `root` (nothing is created or checked).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The directory itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Creates the directory (and its parents) if needed.
    pub fn create(&self) -> std::io::Result<()> {
        std::fs::create_dir_all(&self.root)
    }

    /// The effective config the replay wrote.
    pub fn config_file(&self) -> PathBuf {
        self.root.join("config.toml")
    }

    /// The config a process of this run uses: `explicit` when given, else the run's
    /// `config.toml` if the replay wrote one, else none (the built-in defaults).
    pub fn config_or(&self, explicit: Option<PathBuf>) -> Option<PathBuf> {
        explicit.or_else(|| Some(self.config_file()).filter(|p| p.is_file()))
    }

    /// The frame layout the replay wrote, one line.
    pub fn layout_file(&self) -> PathBuf {
        self.root.join("layout.txt")
    }

    /// The replay's status as JSON.
    pub fn status_json(&self) -> PathBuf {
        self.root.join("replay-status.json")
    }

    /// The replay's status as one line of text.
    pub fn status_txt(&self) -> PathBuf {
        self.root.join("replay-status.txt")
    }

    /// The shard directory, or the symlink to it in `/dev/shm`.
    pub fn shards(&self) -> PathBuf {
        self.root.join("shards")
    }

    /// The learner's directory.
    pub fn learner(&self) -> PathBuf {
        self.root.join("learner")
    }

    /// The learner's metrics, one JSON object a line.
    pub fn metrics_file(&self) -> PathBuf {
        self.learner().join("metrics.jsonl")
    }

    /// The learner's checkpoints.
    pub fn checkpoints(&self) -> PathBuf {
        self.learner().join("checkpoints")
    }

    /// The launcher's log files.
    pub fn logs(&self) -> PathBuf {
        self.root.join("logs")
    }

    /// The launcher's own log.
    pub fn launch_log(&self) -> PathBuf {
        self.logs().join("launch.log")
    }

    /// The launcher's pid files (while it runs).
    pub fn pids(&self) -> PathBuf {
        self.root.join("pids")
    }

    /// The `/dev/shm` shard directory of the run whose directory has the canonical path
    /// `canonical`.
    pub fn shm_shards_for(canonical: &Path) -> PathBuf {
        PathBuf::from(format!(
            "{SHM_SHARDS_PREFIX}{:016x}",
            Self::hash_of(canonical)
        ))
    }

    /// The parent directory of every `/dev/shm` shard directory, and their name prefix.
    pub fn shm_shards_parent() -> (&'static Path, &'static str) {
        let (parent, prefix) = SHM_SHARDS_PREFIX
            .rsplit_once('/')
            .unwrap_or(("/dev/shm", "sacnav-shards-"));
        (Path::new(parent), prefix)
    }

    /// The hash that names a run's shared resources (its `/dev/shm` shards, its iceoryx2
    /// prefix): of the directory's canonical path.
    pub fn hash_of(canonical: &Path) -> u64 {
        xxhash_rust::xxh3::xxh3_64(canonical.as_os_str().as_encoded_bytes())
    }
}
