//! The `[learner]` table: what the learner trains, on which device, and how fast it may
//! consume the replay.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// `[learner]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawLearnerConfig {
    /// Device the networks train on (default "flex", burn's CPU backend).
    pub device: String,
    /// Network preset (default "small": pooled images, a few convolutions, LSTM 128).
    pub preset: String,
    /// Observations the policy reads, of rgb, depth, mask, lidar (default all four).
    pub modalities: Vec<String>,
    /// Images are average-pooled by this factor first (default 4).
    pub image_scale: u32,
    /// Steps that must be stored before training starts (default 2000).
    pub min_stored_steps: u64,
    /// Most sampled steps per inserted step; training waits when it would exceed it
    /// (default 32).
    pub max_sample_ratio: f64,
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
}

impl Default for RawLearnerConfig {
    fn default() -> Self {
        Self {
            device: "flex".into(),
            preset: "small".into(),
            modalities: ["rgb", "depth", "mask", "lidar"].map(String::from).to_vec(),
            image_scale: 4,
            min_stored_steps: 2000,
            max_sample_ratio: 32.0,
            checkpoint_every: 500,
            keep_checkpoints: 2,
            metrics_every: 10,
            publish_every: 50,
            seed: 0,
        }
    }
}

/// Checked `[learner]` values.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerConfig {
    /// Device name.
    pub device: String,
    /// Network preset.
    pub preset: String,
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
    /// Steps stored before training.
    pub min_stored_steps: u64,
    /// Cap of sampled per inserted steps.
    pub max_sample_ratio: f64,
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
}

impl LearnerConfig {
    /// Checks `r`; the error names the field.
    pub fn from_raw(r: &RawLearnerConfig) -> Result<Self, ConfigError> {
        let err = |field: &'static str, value: String, reason: &str| ConfigError::Field {
            field,
            value,
            reason: reason.to_string(),
        };
        if !matches!(r.device.as_str(), "flex" | "cpu") {
            return Err(err(
                "learner.device",
                r.device.clone(),
                "this build runs \"flex\" (burn's CPU backend)",
            ));
        }
        if r.preset != "small" {
            return Err(err(
                "learner.preset",
                r.preset.clone(),
                "the presets built are: \"small\"",
            ));
        }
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
        if r.image_scale == 0 || r.image_scale > 64 {
            return Err(err(
                "learner.image_scale",
                r.image_scale.to_string(),
                "must be within 1..=64",
            ));
        }
        if !(r.max_sample_ratio.is_finite() && r.max_sample_ratio > 0.0) {
            return Err(err(
                "learner.max_sample_ratio",
                r.max_sample_ratio.to_string(),
                "must be a positive number",
            ));
        }
        for (field, v) in [
            ("learner.checkpoint_every", r.checkpoint_every),
            ("learner.metrics_every", r.metrics_every),
            ("learner.publish_every", r.publish_every),
            ("learner.keep_checkpoints", u64::from(r.keep_checkpoints)),
        ] {
            if v == 0 {
                return Err(err(field, v.to_string(), "must be positive"));
            }
        }
        Ok(Self {
            device: r.device.clone(),
            preset: r.preset.clone(),
            rgb,
            depth,
            mask,
            lidar,
            image_scale: r.image_scale as usize,
            min_stored_steps: r.min_stored_steps,
            max_sample_ratio: r.max_sample_ratio,
            checkpoint_every: r.checkpoint_every,
            keep_checkpoints: r.keep_checkpoints as usize,
            metrics_every: r.metrics_every,
            publish_every: r.publish_every,
            seed: r.seed,
        })
    }
}
