//! The `[learner]` table: what the learner trains, on which device, and how fast it may
//! consume the replay.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// The longest `learner.act_window`: each step of a lane re-runs the LSTM over that many
/// steps.
pub const MAX_ACT_WINDOW: u32 = 1000;

/// `[learner]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawLearnerConfig {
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
    pub burn_in: u32,
    /// Steps of context the LSTM acts on, in the collectors and in evaluation: 0 (the
    /// default) carries its state through the whole episode; N runs it, at every step, from a
    /// zero state over the episode's last N steps, as the learner trains it on crops (within
    /// an episode's first N steps the two are the same).
    pub act_window: u32,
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
    pub keep_checkpoints: u32,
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
    pub n_step: u32,
    /// Polyak step of the target critics, every update (default 0.005).
    pub tau: f32,
    /// Entropy temperature α when training starts; it is learned from there (default 1.0).
    /// Against rewards of a few hundredths per step, a large α keeps the policy uniformly
    /// random for thousands of updates.
    pub initial_alpha: f32,
    /// Entropy, in nats, the temperature steers the policy towards (default −2, i.e. −|A|).
    pub target_entropy: f32,
}

impl Default for RawLearnerConfig {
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

    /// The image pooling factor used when `learner.image_scale` is not given.
    pub fn default_image_scale(self) -> u32 {
        match self {
            Self::Small => 4,
            Self::Paper => 1,
        }
    }
}

/// Checked `[learner]` values.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerConfig {
    /// Device name.
    pub device: String,
    /// Network preset.
    pub preset: NetPreset,
    /// RGB is read.
    pub rgb: bool,
    /// Depth is read.
    pub depth: bool,
    /// The goal mask is read.
    pub mask: bool,
    /// LiDAR is read.
    pub lidar: bool,
    /// Image pooling factor.
    pub image_scale: usize,
    /// Warm-up steps at the start of each crop.
    pub burn_in: usize,
    /// Steps of LSTM context when acting (0: the whole episode).
    pub act_window: usize,
    /// Steps stored before training.
    pub min_stored_steps: u64,
    /// Cap of sampled per inserted steps.
    pub max_sample_ratio: f64,
    /// Sampled per inserted steps held in both directions (0: off).
    pub sample_ratio: f64,
    /// Inserted steps either side may run ahead of `sample_ratio`.
    pub sample_ratio_slack: u64,
    /// Updates between checkpoints.
    pub checkpoint_every: u64,
    /// Checkpoints kept.
    pub keep_checkpoints: usize,
    /// Updates between metrics lines.
    pub metrics_every: u64,
    /// Updates between weight publications.
    pub publish_every: u64,
    /// Seed.
    pub seed: u64,
    /// Adam learning rate.
    pub lr: f64,
    /// Discount.
    pub gamma: f32,
    /// Rewards summed before the target bootstraps.
    pub n_step: usize,
    /// Polyak step.
    pub tau: f32,
    /// Initial entropy temperature.
    pub initial_alpha: f32,
    /// Target entropy, nats.
    pub target_entropy: f32,
}

impl LearnerConfig {
    /// Checks `r`; the error names the field.
    pub fn from_raw(r: &RawLearnerConfig) -> Result<Self, ConfigError> {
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
        let preset = match r.preset.as_str() {
            "small" => NetPreset::Small,
            "paper" => NetPreset::Paper,
            other => {
                return Err(err(
                    "learner.preset",
                    other.to_string(),
                    "must be \"small\" or \"paper\"",
                ));
            }
        };
        let (mut rgb, mut depth, mut mask, mut lidar) = (false, false, false, false);
        for m in &r.modalities {
            match m.as_str() {
                "rgb" => rgb = true,
                "depth" => depth = true,
                "mask" | "det" => mask = true,
                "lidar" => lidar = true,
                other => {
                    return Err(err(
                        "learner.modalities",
                        other.to_string(),
                        "must be among rgb, depth, mask, lidar",
                    ));
                }
            }
        }
        let image_scale = r.image_scale.unwrap_or(preset.default_image_scale());
        if image_scale == 0 || image_scale > 64 {
            return Err(err(
                "learner.image_scale",
                image_scale.to_string(),
                "must be within 1..=64",
            ));
        }
        if r.act_window > MAX_ACT_WINDOW {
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
            ("learner.keep_checkpoints", u64::from(r.keep_checkpoints)),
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
        Ok(Self {
            device: r.device.clone(),
            preset,
            rgb,
            depth,
            mask,
            lidar,
            image_scale: image_scale as usize,
            burn_in: r.burn_in as usize,
            act_window: r.act_window as usize,
            min_stored_steps: r.min_stored_steps,
            max_sample_ratio: r.max_sample_ratio,
            sample_ratio: r.sample_ratio,
            sample_ratio_slack: r.sample_ratio_slack,
            checkpoint_every: r.checkpoint_every,
            keep_checkpoints: r.keep_checkpoints as usize,
            metrics_every: r.metrics_every,
            publish_every: r.publish_every,
            seed: r.seed,
            lr: r.lr,
            gamma: r.gamma,
            n_step: r.n_step as usize,
            tau: r.tau,

            initial_alpha: r.initial_alpha,
            target_entropy: r.target_entropy,
        })
    }
}
