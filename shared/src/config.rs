//! The run configuration: one TOML file, every field optional with a documented default,
//! validated once at start-up into checked values.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::crop_starts::CropStarts;
use crate::home_config::{HomeConfig, RawHomeConfig};
use crate::layout::{FrameLayout, LayoutConfig, LayoutError};
use crate::learner_config::{LearnerConfig, RawLearnerConfig};
use crate::sim_config::{RawSimConfig, SimConfig};

/// Longest unroll a record can hold: the slots of one index record of the replay store, and
/// the most `replay.max_unroll` may be.
pub const MAX_UNROLL_LIMIT: u32 = 116;

/// Shortest `sampler.crop_len`: a transition needs a step and the step after it.
pub const MIN_CROP_LEN: u32 = 2;

/// The config file as written. Every table and field may be left out.
///
/// ```toml
/// [layout]            # frame layout, see LayoutConfig
/// width = 64
/// height = 64
/// [replay]
/// storage = "shm"     # "shm": shards on /dev/shm (tmpfs), "dir": in the run directory
/// capacity_mib = 1024 # total shard size
/// shard_count = 4
/// max_unroll = 100
/// [collector]
/// episode_len_min = 5
/// episode_len_max = 250
/// [sampler]
/// crop_len = 20
/// batch = 32
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawConfig {
    /// `[layout]`.
    pub layout: LayoutConfig,
    /// `[replay]`.
    pub replay: RawReplayConfig,
    /// `[collector]`.
    pub collector: RawCollectorConfig,
    /// `[sampler]`.
    pub sampler: RawSamplerConfig,
    /// `[home]`.
    pub home: RawHomeConfig,
    /// `[sim]`.
    pub sim: RawSimConfig,
    /// `[learner]`.
    pub learner: RawLearnerConfig,
}

/// Where the replay keeps its shard files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StorageKind {
    /// On `/dev/shm` (tmpfs, RAM): survives any process crash, not a reboot; no page-fault or
    /// writeback cost. The run directory gets a `shards` symlink to it.
    Shm,
    /// In `<run dir>/shards` on whatever file system holds the run directory.
    Dir,
}

/// `[replay]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawReplayConfig {
    /// Shard location (default `"shm"`).
    pub storage: StorageKind,
    /// Total size of all shard files in MiB (default 1024).
    pub capacity_mib: u64,
    /// Number of shard files (default 4).
    pub shard_count: u32,
    /// Longest unroll in steps (default 100, at most 116).
    pub max_unroll: u32,
    /// Most collectors connected at once (default 64).
    pub max_collectors: u32,
    /// Frames each collector may have queued towards the replay (default 32).
    pub subscriber_buffer: u32,
    /// Period of the status file and of collector discovery, ms (default 250).
    pub status_interval_ms: u64,
}

impl Default for RawReplayConfig {
    fn default() -> Self {
        Self {
            storage: StorageKind::Shm,
            capacity_mib: 1024,
            shard_count: 4,
            max_unroll: 100,
            max_collectors: 64,
            subscriber_buffer: 32,
            status_interval_ms: 250,
        }
    }
}

/// `[collector]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawCollectorConfig {
    /// Shortest synthetic episode, steps (default 5).
    pub episode_len_min: u32,
    /// Longest synthetic episode, steps (default 250).
    pub episode_len_max: u32,
    /// How long a send may wait for a full replay queue before the replay is presumed dead
    /// and the collector reconnects, ms (default 2000).
    pub send_timeout_ms: u64,
}

impl Default for RawCollectorConfig {
    fn default() -> Self {
        Self {
            episode_len_min: 5,
            episode_len_max: 250,
            send_timeout_ms: 2000,
        }
    }
}

/// `[sampler]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawSamplerConfig {
    /// Crop length T, steps (default 20; at least 2, at most `replay.max_unroll`).
    pub crop_len: u32,
    /// Crops per batch B (default 32).
    pub batch: u32,
    /// Where crops may start: "inside" (the default; every crop lies inside its unroll, so an
    /// unroll's last step is in one crop position where a middle step is in T) or
    /// "every_step" (a crop may start at every step, padded past the unroll's end, so the
    /// last step is in T positions like the others).
    pub crop_starts: String,
}

impl Default for RawSamplerConfig {
    fn default() -> Self {
        Self {
            crop_len: 20,
            batch: 32,
            crop_starts: CropStarts::Inside.name().into(),
        }
    }
}

/// A config value that cannot be used, naming the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this schema.
    #[error("config file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (names the line and the field).
        message: String,
    },
    /// A field is out of range.
    #[error("{field} = {value}: {reason}")]
    Field {
        /// Dotted field name, e.g. `replay.capacity_mib`.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// The layout is invalid.
    #[error(transparent)]
    Layout(#[from] LayoutError),
}

/// Checked `[replay]` values.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayConfig {
    /// Shard location.
    pub storage: StorageKind,
    /// The capacity as configured, MiB (for messages; the slots below are what it gives).
    pub capacity_mib: u64,
    /// Number of shard files.
    pub shard_count: u32,
    /// Frame slots per shard file.
    pub slots_per_shard: u64,
    /// Longest unroll, steps.
    pub max_unroll: u32,
    /// Most collectors connected at once.
    pub max_collectors: u32,
    /// Subscriber queue depth per collector.
    pub subscriber_buffer: u32,
    /// Status and discovery period.
    pub status_interval: std::time::Duration,
}

impl ReplayConfig {
    /// Frame slots over all shards.
    pub fn total_slots(&self) -> u64 {
        self.slots_per_shard * u64::from(self.shard_count)
    }
}

/// Checked `[collector]` values.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectorConfig {
    /// Shortest synthetic episode.
    pub episode_len_min: u32,
    /// Longest synthetic episode.
    pub episode_len_max: u32,
    /// Bounded wait on a full replay queue.
    pub send_timeout: std::time::Duration,
}

/// Checked `[sampler]` values.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplerConfig {
    /// Crop length T.
    pub crop_len: u32,
    /// Crops per batch B.
    pub batch: u32,
    /// Where crops may start.
    pub crop_starts: CropStarts,
}

/// The checked configuration of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The frame layout.
    pub layout: FrameLayout,
    /// Replay settings.
    pub replay: ReplayConfig,
    /// Collector settings.
    pub collector: CollectorConfig,
    /// Sampler settings.
    pub sampler: SamplerConfig,
    /// Home generator settings.
    pub home: HomeConfig,
    /// Robot and simulation settings.
    pub sim: SimConfig,
    /// Learner settings.
    pub learner: LearnerConfig,
    /// The raw values the checked ones came from.
    pub raw: RawConfig,
}

fn field_err(field: &'static str, value: impl ToString, reason: impl Into<String>) -> ConfigError {
    ConfigError::Field {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl Config {
    /// Reads and checks `path`, or the defaults when `path` is `None`.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigError> {
        let Some(path) = path else {
            return Self::from_raw(RawConfig::default());
        };
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses and checks TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        Self::from_raw(raw)
    }

    /// Checks raw values.
    pub fn from_raw(raw: RawConfig) -> Result<Self, ConfigError> {
        let layout = FrameLayout::new(&raw.layout)?;
        let r = &raw.replay;
        if r.shard_count == 0 || r.shard_count > 4096 {
            return Err(field_err(
                "replay.shard_count",
                r.shard_count,
                "must be within 1..=4096",
            ));
        }
        if r.max_unroll == 0 || r.max_unroll > MAX_UNROLL_LIMIT {
            return Err(field_err(
                "replay.max_unroll",
                r.max_unroll,
                format!("must be within 1..={MAX_UNROLL_LIMIT}"),
            ));
        }
        if r.max_collectors == 0 || r.max_collectors > 4096 {
            return Err(field_err(
                "replay.max_collectors",
                r.max_collectors,
                "must be within 1..=4096",
            ));
        }
        if r.subscriber_buffer == 0 || r.subscriber_buffer > 4096 {
            return Err(field_err(
                "replay.subscriber_buffer",
                r.subscriber_buffer,
                "must be within 1..=4096",
            ));
        }
        if r.status_interval_ms == 0 || r.status_interval_ms > 60_000 {
            return Err(field_err(
                "replay.status_interval_ms",
                r.status_interval_ms,
                "must be within 1..=60000",
            ));
        }
        let slot_bytes = layout.frame_bytes() as u64;
        let slots_per_shard =
            r.capacity_mib.saturating_mul(1 << 20) / slot_bytes / u64::from(r.shard_count);
        // Open unrolls pin their slots; the ring must always have room beyond them.
        let needed = 2 * u64::from(r.max_unroll) * u64::from(r.max_collectors);
        if slots_per_shard * u64::from(r.shard_count) < needed
            || slots_per_shard > u64::from(u32::MAX)
        {
            return Err(field_err(
                "replay.capacity_mib",
                r.capacity_mib,
                format!(
                    "must hold at least 2 × max_unroll × max_collectors = {needed} frames of {slot_bytes} bytes \
                     (and at most 2^32 per shard); lower replay.max_collectors or raise the capacity"
                ),
            ));
        }
        let c = &raw.collector;
        if c.episode_len_min == 0 || c.episode_len_min > c.episode_len_max {
            return Err(field_err(
                "collector.episode_len_min",
                c.episode_len_min,
                format!(
                    "must be within 1..=collector.episode_len_max ({})",
                    c.episode_len_max
                ),
            ));
        }
        if c.send_timeout_ms == 0 {
            return Err(field_err(
                "collector.send_timeout_ms",
                0,
                "must be positive",
            ));
        }
        let s = &raw.sampler;
        if s.crop_len < MIN_CROP_LEN || s.crop_len > r.max_unroll {
            return Err(field_err(
                "sampler.crop_len",
                s.crop_len,
                format!(
                    "must be within {MIN_CROP_LEN}..=replay.max_unroll ({}): a transition \
                     needs a step and the next",
                    r.max_unroll
                ),
            ));
        }
        if s.crop_len.saturating_add(raw.learner.burn_in) > r.max_unroll {
            return Err(field_err(
                "learner.burn_in",
                raw.learner.burn_in,
                format!(
                    "sampler.crop_len ({}) + learner.burn_in must be within replay.max_unroll ({})",
                    s.crop_len, r.max_unroll
                ),
            ));
        }
        if raw.learner.n_step == 0 || raw.learner.n_step > s.crop_len {
            return Err(field_err(
                "learner.n_step",
                raw.learner.n_step,
                format!("must be within 1..=sampler.crop_len ({})", s.crop_len),
            ));
        }
        if s.batch == 0 || s.batch > 65_536 {
            return Err(field_err(
                "sampler.batch",
                s.batch,
                "must be within 1..=65536",
            ));
        }
        let crop_starts = s
            .crop_starts
            .parse::<CropStarts>()
            .map_err(|reason| field_err("sampler.crop_starts", &s.crop_starts, reason))?;
        let l = &raw.learner;
        let per_update = u64::from(s.batch) * u64::from(s.crop_len.saturating_add(l.burn_in));
        if l.sample_ratio > 0.0
            && l.sample_ratio * (l.sample_ratio_slack as f64) < per_update as f64
        {
            return Err(field_err(
                "learner.sample_ratio_slack",
                l.sample_ratio_slack,
                format!(
                    "times learner.sample_ratio ({}) must cover one update's sampled steps, \
                     sampler.batch × (sampler.crop_len + learner.burn_in) = {per_update}",
                    l.sample_ratio
                ),
            ));
        }
        Ok(Self {
            layout,
            replay: ReplayConfig {
                storage: r.storage,
                capacity_mib: r.capacity_mib,
                shard_count: r.shard_count,
                slots_per_shard,
                max_unroll: r.max_unroll,
                max_collectors: r.max_collectors,
                subscriber_buffer: r.subscriber_buffer,
                status_interval: std::time::Duration::from_millis(r.status_interval_ms),
            },
            collector: CollectorConfig {
                episode_len_min: c.episode_len_min,
                episode_len_max: c.episode_len_max,
                send_timeout: std::time::Duration::from_millis(c.send_timeout_ms),
            },
            home: HomeConfig::from_raw(&raw.home)?,
            sim: SimConfig::from_raw(&raw.sim)?,
            learner: LearnerConfig::from_raw(&raw.learner)?,
            sampler: SamplerConfig {
                crop_len: s.crop_len,
                batch: s.batch,
                crop_starts,
            },
            raw,
        })
    }

    /// The configuration as TOML (every field, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.raw).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        let c = Config::load(None).unwrap();
        assert_eq!(c.layout.frame_bytes(), 35584);
        assert_eq!(c.replay.total_slots(), 30172);
        assert_eq!(Config::from_toml(&c.to_toml(), "round trip").unwrap(), c);
    }

    #[test]
    fn the_shipped_configs_are_valid() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let c = Config::load(Some(&path)).unwrap_or_else(|e| panic!("{path:?}: {e}"));
                assert_eq!(
                    c.layout.frame_bytes(),
                    35584,
                    "{path:?} keeps the default layout"
                );
                checked += 1;
            }
        }
        assert!(checked >= 1, "no config in {dir:?}");
        let easy = Config::load(Some(&dir.join("easy.toml"))).unwrap();
        assert_eq!(easy.sim.progress_weight, 1.0);
        assert!(easy.sim.max_start_distance <= 4.0);
        let paper = Config::load(Some(&dir.join("paper.toml"))).unwrap();
        let defaults = Config::load(None).unwrap();
        assert_eq!(
            paper.home, defaults.home,
            "paper.toml keeps the paper's homes"
        );
        assert_eq!(
            paper.sim, defaults.sim,
            "paper.toml keeps the paper's episodes and reward"
        );
    }

    #[test]
    fn errors_name_the_field() {
        let e = Config::from_toml("[replay]\nmax_unroll = 500\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("replay.max_unroll = 500"), "{e}");
        let e = Config::from_toml("[replay]\ncapacity_mib = 1\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("replay.capacity_mib = 1"), "{e}");
        let e = Config::from_toml("[sampler]\ncrop_len = 0\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("sampler.crop_len"), "{e}");
        let e = Config::from_toml("[sampler]\ncrop_len = 1\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("sampler.crop_len = 1"), "{e}");
        assert!(
            e.to_string().contains("within 2..=replay.max_unroll"),
            "{e}"
        );
        let two = Config::from_toml("[sampler]\ncrop_len = 2\n[learner]\nn_step = 2\n", "t");
        assert_eq!(two.unwrap().sampler.crop_len, MIN_CROP_LEN);
        let e = Config::from_toml("[learner]\nn_step = 0\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("learner.n_step"), "{e}");
        let e = Config::from_toml("[learner]\nn_step = 21\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("learner.n_step"), "{e}");
        let e = Config::from_toml("[sampler]\ncrop_starts = \"anywhere\"\n", "t").unwrap_err();

        assert!(e.to_string().starts_with("sampler.crop_starts"), "{e}");
        let ok = Config::from_toml("[sampler]\ncrop_starts = \"every_step\"\n", "t").unwrap();
        assert_eq!(ok.sampler.crop_starts, CropStarts::EveryStep);
        let e = Config::from_toml("[learner]\nburn_in = 90\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("learner.burn_in"), "{e}");
        let e = Config::from_toml("[learner]\npreset = \"huge\"\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("learner.preset"), "{e}");
        for (toml, field) in [
            ("lr = 0.0", "learner.lr = 0"),
            ("gamma = 1.5", "learner.gamma = 1.5"),
            ("tau = -0.1", "learner.tau = -0.1"),
            ("initial_alpha = 0.0", "learner.initial_alpha = 0"),
            ("target_entropy = nan", "learner.target_entropy = NaN"),
            ("act_window = 1001", "learner.act_window = 1001"),
            ("sample_ratio = -1.0", "learner.sample_ratio = -1"),
            ("sample_ratio = 40.0", "learner.sample_ratio = 40"),
            ("sample_ratio_slack = 0", "learner.sample_ratio_slack = 0"),
            // 8 × 10 sampled steps are fewer than one update's 32 × 20.
            (
                "sample_ratio = 8.0\nsample_ratio_slack = 10",
                "learner.sample_ratio_slack = 10",
            ),
        ] {
            let e = Config::from_toml(&format!("[learner]\n{toml}\n"), "t").unwrap_err();
            assert!(e.to_string().starts_with(field), "{toml}: {e}");
        }
        let tuned = Config::from_toml("[learner]\ninitial_alpha = 0.01\nlr = 1e-3\n", "t").unwrap();
        assert_eq!(
            (tuned.learner.initial_alpha, tuned.learner.lr),
            (0.01, 1e-3)
        );
        let paper =
            Config::from_toml("[learner]\npreset = \"paper\"\nburn_in = 40\n", "t").unwrap();
        assert_eq!(paper.learner.preset, crate::NetPreset::Paper);
        assert_eq!((paper.learner.image_scale, paper.learner.burn_in), (1, 40));
        assert_eq!(Config::load(None).unwrap().learner.image_scale, 4);
        let e = Config::from_toml("[replay]\nbogus = 1\n", "t").unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
        let e = Config::from_toml("[home]\nextra_room_types = [\"garage\"]\n", "t").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("home.extra_room_types = \"garage\""),
            "{e}"
        );
        let e = Config::from_toml("[home]\narea_min = 300.0\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("home.area_min"), "{e}");
        let e = Config::from_toml("[home]\ndoor_min = -1.0\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("home.door_min = -1"), "{e}");
        let e = Config::from_toml("[home]\nrooms_min = 9\nrooms_max = 5\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("home.rooms_min = 9"), "{e}");
        let e = Config::from_toml("[sim]\nmax_linear = -0.5\n", "t").unwrap_err();
        assert!(e.to_string().starts_with("sim.max_linear = -0.5"), "{e}");
        let e = Config::from_toml("[sim]\ncollision = \"bounce\"\n", "t").unwrap_err();
        assert!(e.to_string().contains("bounce"), "{e}");
        let e = Config::from_toml("[layout]\nwidth = 0\n", "t").unwrap_err();
        assert!(e.to_string().contains("layout.width"), "{e}");
    }
}
