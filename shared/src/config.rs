//! The run configuration: one TOML file ([`ConfigFile`]), every field optional with a
//! documented default, each table's fields declared once with their checks, checked once at
//! start-up.

use std::path::Path;

use crate::bridge_config::BridgeConfig;
use crate::collector_config::CollectorConfig;
use crate::config_error::{ConfigError, field_err};
use crate::config_file::ConfigFile;
use crate::home_config::HomeConfig;
use crate::layout::FrameLayout;
use crate::learner_config::LearnerConfig;
use crate::replay_config::ReplayConfig;
use crate::sampler_config::SamplerConfig;
use crate::sim_config::SimConfig;

/// Longest unroll a record can hold: the slots of one index record of the replay store, and
/// the most `replay.max_unroll` may be.
pub const MAX_UNROLL_LIMIT: u32 = 116;

/// Shortest `sampler.crop_len`: a transition needs a step and the step after it.
pub const MIN_CROP_LEN: u32 = 2;

/// The checked configuration of a run: the config file's tables, each checked, and the frame
/// layout they give.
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
    /// The bridge's certificates.
    pub bridge: BridgeConfig,
}

impl Config {
    /// Reads and checks `path`, or the defaults when `path` is `None`.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigError> {
        let Some(path) = path else {
            return Self::from_file(ConfigFile::default());
        };
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses and checks TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let file: ConfigFile = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        Self::from_file(file)
    }

    /// Checks a config file's values: each table's own ranges, then the rules between tables.
    pub fn from_file(file: ConfigFile) -> Result<Self, ConfigError> {
        let layout = FrameLayout::new(&file.layout)?;
        let r = &file.replay;
        r.check()?;
        let slot_bytes = layout.frame_bytes() as u64;
        let slots_per_shard = r.slots_per_shard(layout.frame_bytes());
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
        file.collector.check()?;
        let s = &file.sampler;
        let l = &file.learner;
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
        let crop_len = s.crop_len as usize;
        if crop_len.saturating_add(l.burn_in) > r.max_unroll as usize {
            return Err(field_err(
                "learner.burn_in",
                l.burn_in,
                format!(
                    "sampler.crop_len ({}) + learner.burn_in must be within replay.max_unroll ({})",
                    s.crop_len, r.max_unroll
                ),
            ));
        }
        if l.n_step == 0 || l.n_step > crop_len {
            return Err(field_err(
                "learner.n_step",
                l.n_step,
                format!("must be within 1..=sampler.crop_len ({})", s.crop_len),
            ));
        }
        s.check()?;
        let per_update = u64::from(s.batch) * (crop_len + l.burn_in) as u64;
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
        file.home.check()?;
        file.sim.check()?;
        file.learner.check()?;
        file.bridge.check()?;
        let ConfigFile {
            layout: _,
            replay,
            collector,
            sampler,
            home,
            sim,
            learner,
            bridge,
        } = file;
        Ok(Self {
            layout,
            replay,
            collector,
            sampler,
            home,
            sim,
            learner,
            bridge,
        })
    }

    /// Frame slots per shard file.
    pub fn slots_per_shard(&self) -> u64 {
        self.replay.slots_per_shard(self.layout.frame_bytes())
    }

    /// Frame slots over all shards.
    pub fn total_slots(&self) -> u64 {
        self.slots_per_shard() * u64::from(self.replay.shard_count)
    }

    /// The config file these values came from (every field, defaults filled in), e.g. to
    /// change a field and check it again with [`Config::from_file`].
    pub fn to_file(&self) -> ConfigFile {
        ConfigFile {
            layout: self.layout.config().clone(),
            replay: self.replay.clone(),
            collector: self.collector.clone(),
            sampler: self.sampler.clone(),
            home: self.home.clone(),
            sim: self.sim.clone(),
            learner: self.learner.clone(),
            bridge: self.bridge.clone(),
        }
    }

    /// The configuration as TOML (every field, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.to_file()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crop_starts::CropStarts;

    #[test]
    fn a_missing_file_names_it_and_says_why_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("absent.toml");
        let e = Config::load(Some(&path)).unwrap_err();
        let top = e.to_string();
        assert_eq!(top, format!("cannot read config file {}", path.display()));
        let why = std::error::Error::source(&e).map(|s| s.to_string());
        assert!(
            why.is_some_and(|w| !w.is_empty() && !top.contains(&w)),
            "{top}"
        );
    }

    #[test]
    fn defaults_are_valid() {
        let c = Config::load(None).unwrap();
        assert_eq!(c.layout.frame_bytes(), 35584);
        assert_eq!(c.total_slots(), 30172);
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
    fn the_bridge_certificates_go_together() {
        let e = Config::from_toml("[bridge]\nca_certificate = \"ca.pem\"\n", "t").unwrap_err();
        assert!(
            e.to_string().starts_with("bridge.certificate = (not set)"),
            "{e}"
        );
        let e = Config::from_toml(
            "[bridge]\nca_certificate = \"ca.pem\"\ncertificate = \"me.pem\"\n",
            "t",
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("bridge.private_key = (not set)"),
            "{e}"
        );
        let all = Config::from_toml(
            "[bridge]\nca_certificate = \"ca.pem\"\ncertificate = \"me.pem\"\nprivate_key = \"me-key.pem\"\n",
            "t",
        )
        .unwrap();
        assert!(all.bridge.has_certificates());
        assert_eq!(
            Config::from_toml(&all.to_toml(), "round trip").unwrap(),
            all
        );
        let none = Config::load(None).unwrap();
        assert!(!none.bridge.has_certificates());
        assert!(!none.to_toml().contains("[bridge]\nca_certificate"));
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
        assert_eq!(ok.sampler.crop_starts(), CropStarts::EveryStep);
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
        assert_eq!(paper.learner.preset(), crate::NetPreset::Paper);
        assert_eq!(
            (paper.learner.image_scale(), paper.learner.burn_in),
            (1, 40)
        );
        assert_eq!(Config::load(None).unwrap().learner.image_scale(), 4);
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
