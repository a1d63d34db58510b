//! The arguments of `sacnav-learner bench`: a run directory's config with some of its
//! `[learner]` and `[sampler]` values overridden.

use std::path::PathBuf;

use sacnav_shared::{Config, ConfigError, RunDir};

/// Arguments of `sacnav-learner bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct UpdateBenchArgs {
    /// Run directory whose store is sampled.
    #[arg(long)]
    pub dir: PathBuf,
    /// Config file (TOML); default: the run directory's `config.toml` if there is one,
    /// else the defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Network preset: small or paper (default: `learner.preset`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Observations the policy reads (the paper's ablations drop some): rgb, depth, mask
    /// (Det), lidar; the previous action, bump bit and goal are always read (default:
    /// `learner.modalities`).
    #[arg(long, value_delimiter = ',')]
    pub modalities: Option<Vec<String>>,
    /// Warm-up steps before each crop's trained steps (default: `learner.burn_in`).
    #[arg(long)]
    pub burn_in: Option<usize>,
    /// Crops per batch (default: `sampler.batch`).
    #[arg(long)]
    pub batch: Option<u32>,
    /// Trained steps per crop (default: `sampler.crop_len`).
    #[arg(long)]
    pub crop_len: Option<u32>,
    /// Timed updates (after two untimed ones).
    #[arg(long, default_value_t = 8)]
    pub updates: usize,
    /// Device (default: `learner.device`).
    #[arg(long)]
    pub device: Option<String>,
}

impl UpdateBenchArgs {
    /// The config the bench runs with: the run's (or `--config`) with the flags applied,
    /// checked.
    pub fn config(&self) -> Result<Config, ConfigError> {
        let path = RunDir::new(&self.dir).config_or(self.config.clone());
        let mut file = Config::load(path.as_deref())?.to_file();
        if let Some(p) = &self.preset {
            file.learner.preset = p.clone();
        }
        if let Some(m) = &self.modalities {
            file.learner.modalities = m.iter().filter(|m| !m.is_empty()).cloned().collect();
        }
        if let Some(b) = self.burn_in {
            file.learner.burn_in = b;
        }
        if let Some(d) = &self.device {
            file.learner.device = d.clone();
        }
        if let Some(b) = self.batch {
            file.sampler.batch = b;
        }
        if let Some(c) = self.crop_len {
            file.sampler.crop_len = c;
        }
        Config::from_file(file)
    }
}
