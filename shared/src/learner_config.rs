//! The `[learner]` table: what the learner trains, on which device, and how fast it may
//! consume the replay.

use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;

/// The longest `learner.act_window`: each step of a lane re-runs the LSTM over that many
/// steps.
pub const MAX_ACT_WINDOW: u32 = 1000;

/// The `[learner]` table; [`LearnerConfig::check`] holds each field's range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnerConfig {
    /// Device the networks train on: "auto" (burn's wgpu backend where a GPU is present, else
    /// "flex"), "wgpu" (the GPU backend, whatever adapter there is) or "flex" (burn's CPU
    /// backend; "cpu" is the same). Default "auto".
    pub device: String,
    /// Network preset: "small" (pooled images, a few convolutions, LSTM 128; for CPUs) or
    /// "paper" (ResNet-50 with channels ÷ 4, LSTM 512; for GPUs). Default "small".
    pub preset: String,
    /// Observations the policy reads, of rgb, depth, mask, lidar (default all four).
    pub modalities: Vec<String>,
    /// Images are average-pooled by this factor first (default 4 for "small", 1 for "paper").
    pub image_scale: Option<u32>,
    /// Steps at the start of each crop that only warm up the LSTM state: no loss, no gradient
    /// (default 0: every crop starts from a zero state). The sampler then cuts crops of
    /// `sampler.crop_len + burn_in` steps.
    pub burn_in: usize,
    /// Steps of context the LSTM acts on, in the collectors and in evaluation: 0 (the
    /// default) carries its state through the whole episode; N runs it, at every step, from a
    /// zero state over the episode's last N steps, as the learner trains it on crops (within
    /// an episode's first N steps the two are the same).
    pub act_window: usize,
    /// Steps that must be stored before training starts (default 2000).
    pub min_stored_steps: u64,
    /// Most sampled steps per inserted step; training waits when it would exceed it
    /// (default 32).
    pub max_sample_ratio: f64,
    /// Sampled steps per inserted step the run holds, in both directions: the learner waits
    /// when it is ahead, the collectors wait when they are (Reverb's sample-to-insert ratio;
    /// steps stored before `min_stored_steps` are not counted). 0, the default: collectors
    /// never wait and the learner trains as fast as it can, under `max_sample_ratio`. At most
    /// `max_sample_ratio`.
    pub sample_ratio: f64,
    /// Inserted steps either side may run ahead of `sample_ratio` (default 5000). Times
    /// `sample_ratio`, it must cover one update's sampled steps, `sampler.batch` ×
    /// (`sampler.crop_len` + `burn_in`).
    pub sample_ratio_slack: u64,
    /// Updates between checkpoints (default 500).
    pub checkpoint_every: u64,
    /// Checkpoints kept (default 2).
    pub keep_checkpoints: usize,
    /// Updates between metrics lines (default 10).
    pub metrics_every: u64,
    /// Updates between publications of the actor's weights to the collectors (default 50).
    pub publish_every: u64,
    /// Seed of the networks, the noise and the sampler (default 0).
    pub seed: u64,
    /// Adam learning rate of the actor, the critics and the temperature (default 3.16e-4, the
    /// paper's).
    pub lr: f64,
    /// Discount γ (default 0.99).
    pub gamma: f32,
    /// Rewards the critic's target sums before it bootstraps: 1 (the default) is the
    /// one-step target r + γ v′; n sums up to n rewards of the crop, γ-discounted, stopping
    /// at an episode's end, a truncation or the crop's end, then adds the discounted value
    /// after the last. Within 1..=`sampler.crop_len`.
    pub n_step: usize,
    /// Polyak step of the target critics, every update (default 0.005).
    pub tau: f32,
    /// Entropy temperature α when training starts; it is learned from there (default 1.0).
    /// Against rewards of a few hundredths per step, a large α keeps the policy uniformly
    /// random for thousands of updates.
    pub initial_alpha: f32,
    /// Entropy, in nats, the temperature steers the policy towards (default −2, i.e. −|A|).
    pub target_entropy: f32,
}

impl Default for LearnerConfig {
    fn default() -> Self {
        Self {
            device: "auto".into(),
            preset: "small".into(),
            modalities: ["rgb", "depth", "mask", "lidar"].map(String::from).to_vec(),
            image_scale: None,
            burn_in: 0,
            act_window: 0,
            min_stored_steps: 2000,
            max_sample_ratio: 32.0,
            sample_ratio: 0.0,
            sample_ratio_slack: 5000,
            checkpoint_every: 500,
            keep_checkpoints: 2,
            metrics_every: 10,
            publish_every: 50,
            seed: 0,
            lr: 3.16e-4,
            gamma: 0.99,
            n_step: 1,
            tau: 0.005,
            initial_alpha: 1.0,
            target_entropy: -2.0,
        }
    }
}

/// The network presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NetPreset {
    /// Images pooled, two convolutions, LSTM 128: one update of 32 × 20 steps in well under a
    /// second on two CPU cores.
    Small,
    /// The paper's: ResNet-50 with channel counts divided by 4, LSTM 512.
    Paper,
}

impl NetPreset {
    /// The name in the config file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Small => "small",
            Self::Paper => "paper",
        }
    }

    /// The preset named `name` in the config file.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Small, Self::Paper]
            .into_iter()
            .find(|p| p.name() == name)
    }

    /// The image pooling factor used when `learner.image_scale` is not given.
    pub fn default_image_scale(self) -> u32 {
        match self {
            Self::Small => 4,
            Self::Paper => 1,
        }
    }
}

impl LearnerConfig {
    /// Checks every field against its range; the error names the first that is out of it.
    pub fn check(&self) -> Result<(), ConfigError> {
        let r = self;
        let err = |field: &'static str, value: String, reason: &str| ConfigError::Field {
            field,
            value,
            reason: reason.to_string(),
        };
        if !matches!(r.device.as_str(), "auto" | "flex" | "cpu" | "wgpu") {
            return Err(err(
                "learner.device",
                r.device.clone(),
                "must be \"auto\", \"flex\" (or \"cpu\") or \"wgpu\"",
            ));
        }
        let Some(preset) = NetPreset::from_name(&r.preset) else {
            return Err(err(
                "learner.preset",
                r.preset.clone(),
                "must be \"small\" or \"paper\"",
            ));
        };
        if let Some(other) = r.modalities.iter().find(|m| modality(m).is_none()) {
            return Err(err(
                "learner.modalities",
                other.clone(),
                "must be among rgb, depth, mask, lidar",
            ));
        }
        let image_scale = r.image_scale.unwrap_or(preset.default_image_scale());
        if image_scale == 0 || image_scale > 64 {
            return Err(err(
                "learner.image_scale",
                image_scale.to_string(),
                "must be within 1..=64",
            ));
        }
        if r.act_window > MAX_ACT_WINDOW as usize {
            return Err(err(
                "learner.act_window",
                r.act_window.to_string(),
                &format!("must be within 0..={MAX_ACT_WINDOW}"),
            ));
        }
        if !(r.max_sample_ratio.is_finite() && r.max_sample_ratio > 0.0) {
            return Err(err(
                "learner.max_sample_ratio",
                r.max_sample_ratio.to_string(),
                "must be a positive number",
            ));
        }
        if !(r.sample_ratio.is_finite()
            && r.sample_ratio >= 0.0
            && r.sample_ratio <= r.max_sample_ratio)
        {
            return Err(err(
                "learner.sample_ratio",
                r.sample_ratio.to_string(),
                &format!(
                    "must be within 0..=learner.max_sample_ratio ({})",
                    r.max_sample_ratio
                ),
            ));
        }
        for (field, v) in [
            ("learner.sample_ratio_slack", r.sample_ratio_slack),
            ("learner.checkpoint_every", r.checkpoint_every),
            ("learner.metrics_every", r.metrics_every),
            ("learner.publish_every", r.publish_every),
            ("learner.keep_checkpoints", r.keep_checkpoints as u64),
        ] {
            if v == 0 {
                return Err(err(field, v.to_string(), "must be positive"));
            }
        }
        if !(r.lr.is_finite() && r.lr > 0.0 && r.lr < 1.0) {
            return Err(err("learner.lr", r.lr.to_string(), "must be within (0, 1)"));
        }
        for (field, v) in [("learner.gamma", r.gamma), ("learner.tau", r.tau)] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(err(field, v.to_string(), "must be within (0, 1]"));
            }
        }
        if !(r.initial_alpha.is_finite() && r.initial_alpha > 0.0) {
            return Err(err(
                "learner.initial_alpha",
                r.initial_alpha.to_string(),
                "must be a positive number",
            ));
        }
        if !r.target_entropy.is_finite() {
            return Err(err(
                "learner.target_entropy",
                r.target_entropy.to_string(),
                "must be a finite number",
            ));
        }
        Ok(())
    }

    /// The network preset (`small` for a name that [`LearnerConfig::check`] refuses; a
    /// [`Config`](crate::Config) holds only checked tables).
    pub fn preset(&self) -> NetPreset {
        NetPreset::from_name(&self.preset).unwrap_or(NetPreset::Small)
    }

    /// Whether the policy reads `m` (its name in `learner.modalities`; "det" is the mask).
    fn reads(&self, m: &str) -> bool {
        self.modalities.iter().any(|n| modality(n) == Some(m))
    }

    /// RGB is read.
    pub fn rgb(&self) -> bool {
        self.reads("rgb")
    }

    /// Depth is read.
    pub fn depth(&self) -> bool {
        self.reads("depth")
    }

    /// The goal mask is read.
    pub fn mask(&self) -> bool {
        self.reads("mask")
    }

    /// LiDAR is read.
    pub fn lidar(&self) -> bool {
        self.reads("lidar")
    }

    /// The image pooling factor: `image_scale`, else the preset's.
    pub fn image_scale(&self) -> usize {
        self.image_scale
            .unwrap_or(self.preset().default_image_scale()) as usize
    }
}

/// The modality a `learner.modalities` entry names (`None`: none).
fn modality(name: &str) -> Option<&'static str> {
    match name {
        "rgb" => Some("rgb"),
        "depth" => Some("depth"),
        "mask" | "det" => Some("mask"),
        "lidar" => Some("lidar"),
        _ => None,
    }
}
