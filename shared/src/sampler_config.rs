//! The `[sampler]` table: the crops the learner samples.

use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, field_err};
use crate::crop_starts::CropStarts;

/// The `[sampler]` table; [`SamplerConfig::check`] holds each field's range (`crop_len`'s
/// against `replay.max_unroll` and `learner.burn_in`, in [`Config`](crate::Config)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplerConfig {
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

impl Default for SamplerConfig {
    fn default() -> Self {
        Self {
            crop_len: 20,
            batch: 32,
            crop_starts: CropStarts::Inside.name().into(),
        }
    }
}

impl SamplerConfig {
    /// Where crops may start (`inside` for a name that [`SamplerConfig::check`] refuses; a
    /// [`Config`](crate::Config) holds only checked tables).
    pub fn crop_starts(&self) -> CropStarts {
        self.crop_starts.parse().unwrap_or(CropStarts::Inside)
    }

    /// Checks the fields that need no other table; the error names the first out of range.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.batch == 0 || self.batch > 65_536 {
            return Err(field_err(
                "sampler.batch",
                self.batch,
                "must be within 1..=65536",
            ));
        }
        self.crop_starts
            .parse::<CropStarts>()
            .map_err(|reason| field_err("sampler.crop_starts", &self.crop_starts, reason))?;
        Ok(())
    }
}
