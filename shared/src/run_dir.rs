//! Every path of a run directory, in one place.
//!
//! ```text
//! DIR/
//!   config.toml            the effective config (written by the replay)
//!   layout.txt             the frame layout (written by the replay, checked by collectors)
//!   replay-status.json     the replay's status, rewritten every status interval
//!   inserted-frames        the frames the replay has committed (a CountFile)
//!   shards                 the shard directory, or a symlink to /dev/shm/sacnav-shards-<hash>
//!   learner/metrics.jsonl  the learner's metrics
//!   learner/events.out.tfevents.0.sacnav   the same metrics for TensorBoard
//!   learner/starts.jsonl   one record per learner start: fresh, or resumed from a checkpoint
//!   learner/sampled-steps  the steps the learner has sampled (a CountFile)
//!   learner/checkpoints/   ckpt-<updates>/ (see CheckpointDir)
//!   logs/NAME.log          what the launcher's process NAME wrote (launch.log: the launcher)
//!   logs/NAME.out          a process's standard output, where it is kept apart
//!   pids/NAME.pid          the pid of the launcher's process NAME while it runs
//!   report/                what `scripts/train.sh` leaves (see RunDir::report):
//!     progress.jsonl       the collectors' and the learner's progress, sampled while it trains
//!     heldout.jsonl        the held-out evaluations of checkpoints while it trains
//!     events.out.tfevents.0.sacnav   both, for TensorBoard (collectors/*, heldout/*)
//!     best/ckpt-<updates>  a copy of the checkpoint that scored best on them
//!     final.json, final.md the final evaluation of the learned policy and the baselines
//!     curve.png, index.md  the learning curve and the page that shows everything
//!     episodes/            pictures of the learned policy's final episodes
//!     human/SPLIT-MODE/    what people drove in `sacnav-viewer` (e.g. human/test-stuck/):
//!       RATER.jsonl        the episodes rater RATER finished, one a line
//!       RATER.json         their report, in `sacnav-eval --json`'s schema (policy `human`)
//! ```
//!
//! Every program takes its paths from here, so no file name is spelled twice.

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

    /// The count of frames the replay has committed to the store, mapped by the replay
    /// (writing) and the collectors (reading) to hold `learner.sample_ratio`.
    pub fn insert_counter(&self) -> PathBuf {
        self.root.join("inserted-frames")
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

    /// The learner's metrics as a TensorBoard event file (`learner/<field>` at each update
    /// count a metrics line is written).
    pub fn learner_events(&self) -> PathBuf {
        self.learner().join(crate::EventFile::NAME)
    }

    /// The learner's starts, one JSON object a line: the update count it started from and the
    /// checkpoint it resumed, if any.
    pub fn learner_starts(&self) -> PathBuf {
        self.learner().join("starts.jsonl")
    }

    /// The count of steps the learner has sampled, mapped by the learner (writing) and the
    /// collectors (reading) to hold `learner.sample_ratio` (a [`CountFile`](crate::CountFile)).
    pub fn sample_counter(&self) -> PathBuf {
        self.learner().join("sampled-steps")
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
        self.process_log("launch")
    }

    /// The log of the launcher's process `name` (e.g. `replay`, `collector-0`).
    pub fn process_log(&self, name: &str) -> PathBuf {
        self.logs().join(format!("{name}.log"))
    }

    /// The standard output of the launcher's process `name`, where it is kept apart from its log.
    pub fn process_out(&self, name: &str) -> PathBuf {
        self.logs().join(format!("{name}.out"))
    }

    /// The launcher's pid files (while it runs).
    pub fn pids(&self) -> PathBuf {
        self.root.join("pids")
    }

    /// The pid file of the launcher's process `name`.
    pub fn pid_file(&self, name: &str) -> PathBuf {
        self.pids().join(format!("{name}.pid"))
    }

    /// The result of `sacnav soak` on this run (its kills, restarts, frames and memory).
    pub fn soak_json(&self) -> PathBuf {
        self.root.join("soak.json")
    }

    /// The status of this run's `sacnav-bridge export` (JSON, rewritten every status period).
    pub fn bridge_export_json(&self) -> PathBuf {
        self.root.join("bridge-export-status.json")
    }

    /// The status of this run's `sacnav-bridge import` (JSON, rewritten every status period).
    pub fn bridge_import_json(&self) -> PathBuf {
        self.root.join("bridge-import-status.json")
    }

    /// The training report's directory.
    pub fn report(&self) -> PathBuf {
        self.root.join("report")
    }

    /// Progress samples taken while training, one JSON object a line.
    pub fn progress_file(&self) -> PathBuf {
        self.report().join("progress.jsonl")
    }

    /// Held-out evaluations of checkpoints while training, one JSON object a line.
    pub fn heldout_file(&self) -> PathBuf {
        self.report().join("heldout.jsonl")
    }

    /// The report's TensorBoard event file: the collectors' progress (`collectors/*`) and the
    /// held-out evaluations (`heldout/*`), both at the learner's update count.
    pub fn report_events(&self) -> PathBuf {
        self.report().join(crate::EventFile::NAME)
    }

    /// The checkpoint with the best held-out evaluation so far (one `ckpt-<updates>` copy).
    pub fn best_checkpoints(&self) -> PathBuf {
        self.report().join("best")
    }

    /// A copy of the checkpoint being evaluated on the held-out episodes, kept as the best
    /// if it scores best (the learner may delete the original meanwhile).
    pub fn candidate_checkpoints(&self) -> PathBuf {
        self.report().join(".candidate")
    }

    /// The final evaluation: one report per policy, as JSON.
    pub fn final_json(&self) -> PathBuf {
        self.report().join("final.json")
    }

    /// The final evaluation as Markdown tables.
    pub fn final_md(&self) -> PathBuf {
        self.report().join("final.md")
    }

    /// The learning curve.
    pub fn curve_png(&self) -> PathBuf {
        self.report().join("curve.png")
    }

    /// The report's page.
    pub fn report_index(&self) -> PathBuf {
        self.report().join("index.md")
    }

    /// Pictures of the learned policy's final episodes (with their own `index.md`).
    pub fn report_episodes(&self) -> PathBuf {
        self.report().join("episodes")
    }

    /// What people drove in the viewer on `split` with `mode` collisions
    /// (`report/human/<split>-<mode>/`): one results file and one report per rater.
    pub fn human(&self, split: &str, mode: &str) -> PathBuf {
        self.report().join("human").join(format!("{split}-{mode}"))
    }

    /// The episodes rater `rater` finished there, one JSON object a line, appended as each
    /// ends.
    pub fn human_results(&self, split: &str, mode: &str, rater: &str) -> PathBuf {
        self.human(split, mode).join(format!("{rater}.jsonl"))
    }

    /// The report of those episodes (`sacnav-eval --json`'s schema, policy `human`),
    /// rewritten as each ends.
    pub fn human_report(&self, split: &str, mode: &str, rater: &str) -> PathBuf {
        self.human(split, mode).join(format!("{rater}.json"))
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
