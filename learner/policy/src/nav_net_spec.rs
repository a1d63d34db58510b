//! What the navigation network of a run looks like, from its config.

use burn::tensor::Device;
use sacnav_shared::{Config, NetPreset};

use crate::gaussian_actor::GaussianActorConfig;
use crate::nav_encoder::{NavEncoder, NavEncoderConfig};
use crate::nav_input::NavInputConfig;
use crate::sac_actor::SacActor;

/// The network of a run: the encoder, the head widths and the burn-in of training crops. The
/// learner, the collectors and the evaluator build the same one from the same config.
#[derive(Debug, Clone)]
pub struct NavNetSpec {
    /// The preset it was made from.
    pub preset: NetPreset,
    /// The encoder.
    pub encoder: NavEncoderConfig,
    /// Hidden widths of the heads.
    pub hidden: Vec<usize>,
    /// Warm-up steps at the start of each training crop (not part of the network).
    pub burn_in: usize,
}

impl NavNetSpec {
    /// The network of `config`'s `[learner]` table.
    pub fn from_config(config: &Config) -> Self {
        let lc = &config.learner;
        let input = NavInputConfig {
            rgb: lc.rgb(),
            depth: lc.depth(),
            mask: lc.mask(),
            lidar: lc.lidar(),
            image_scale: lc.image_scale(),
            lidar_range: config.sim.lidar_range,
            actions: config.sim.action_bounds(),
            ..NavInputConfig::default()
        };
        let (w, _) = config.layout.image_size();
        let (encoder, hidden) = match lc.preset() {
            NetPreset::Small => (NavEncoderConfig::small(input, w), vec![128]),
            NetPreset::Paper => (NavEncoderConfig::paper(input, w), vec![256]),
        };
        Self {
            preset: lc.preset(),
            encoder,
            hidden,
            burn_in: lc.burn_in,
        }
    }

    /// Steps per sampled crop: `sampler.crop_len` trained steps after the burn-in.
    pub fn crop_len(&self, config: &Config) -> usize {
        config.sampler.crop_len as usize + self.burn_in
    }

    /// A hash of everything that shapes the network and its inputs: a blob is used only by
    /// networks of the same hash.
    pub fn hash(&self, config: &Config) -> u64 {
        let e = &self.encoder;
        let text = format!(
            "layout={:016x} in={:?} image={:?} lidar={:?} embed={} lstm={} hidden={:?}",
            config.layout.hash(),
            e.input,
            e.image,
            e.lidar_convs,
            e.embed,
            e.lstm,
            self.hidden
        );
        xxhash_rust::xxh3::xxh3_64(text.as_bytes())
    }

    /// A freshly initialised actor (encoder and head) on `device`.
    pub fn actor(&self, device: &Device) -> SacActor<NavEncoder> {
        let enc = self.encoder.init(device);
        let head = GaussianActorConfig {
            hidden: self.hidden.clone(),
            ..GaussianActorConfig::new(self.encoder.lstm, 2)
        }
        .init(device);
        SacActor { enc, head }
    }
}
