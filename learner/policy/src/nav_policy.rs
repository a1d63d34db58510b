//! The learned navigation policy as collectors run it: one step at a time on burn's CPU
//! backend, the LSTM state carried through the episode, weights loaded from published blobs.

use burn::module::Module;
use burn::nn::LstmState;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use sacnav_shared::{CheckpointDir, Config, FrameHeader, RunDir, SplitMix64, latest_checkpoint};
use sacnav_store::CropBatch;

use crate::gaussian_actor::standard_normals;
use crate::nav_encoder::NavEncoder;
use crate::nav_input::{NavInput, NavInputConfig, NavInputError};
use crate::nav_net_spec::NavNetSpec;
use crate::sac_actor::{SacActor, SacCritic};
use crate::twin_critic::TwinCriticConfig;

/// Why a policy blob or an observation was refused.
#[derive(Debug, thiserror::Error)]
pub enum NavPolicyError {
    /// The blob is not a record of this network.
    #[error("policy weights: {0}")]
    Record(String),
    /// The observation cannot be read.
    #[error(transparent)]
    Input(#[from] NavInputError),
}

/// The bytes of an actor's weights (a burn record), for publishing.
pub fn policy_to_bytes(actor: &SacActor<NavEncoder>) -> Result<Vec<u8>, NavPolicyError> {
    actor
        .clone()
        .into_record()
        .into_bytes()
        .map(|b| b.to_vec())
        .map_err(|e| NavPolicyError::Record(e.to_string()))
}

/// A stochastic policy stepping through episodes.
#[derive(Debug)]
pub struct NavPolicy {
    actor: SacActor<NavEncoder>,
    input: NavInputConfig,
    layout: sacnav_shared::FrameLayout,
    device: Device,
    state: Option<LstmState<2>>,
    crop: CropBatch,
    rng: SplitMix64,
    version: u64,
    deterministic: bool,
}

impl NavPolicy {
    /// A policy of `spec` for frames of `config`'s layout, on `device`, its sampling noise
    /// seeded by `seed`; its weights stay at their initial values until [`NavPolicy::load`].
    pub fn new(spec: &NavNetSpec, config: &Config, device: &Device, seed: u64) -> Self {
        Self {
            actor: spec.actor(device),
            input: spec.encoder.input.clone(),
            layout: config.layout.clone(),
            device: device.clone(),
            state: None,
            crop: CropBatch::new(&config.layout, 1, 1),
            rng: SplitMix64::new(seed),
            version: 0,
            deterministic: false,
        }
    }

    /// Acts with the mean action (`tanh` of the Gaussian's mean) instead of sampling, as for
    /// evaluation.
    pub fn set_deterministic(&mut self, deterministic: bool) {
        self.deterministic = deterministic;
    }

    /// Loads published weights (`version` is kept for reporting).
    pub fn load(&mut self, record: &[u8], version: u64) -> Result<(), NavPolicyError> {
        let bytes = Bytes::from_bytes_vec(record.to_vec());
        let record =
            ModuleRecord::from_bytes(bytes).map_err(|e| NavPolicyError::Record(e.to_string()))?;
        self.actor = self
            .actor
            .clone()
            .try_load_record(record)
            .map_err(|e| NavPolicyError::Record(e.to_string()))?;
        self.version = version;
        Ok(())
    }

    /// The version of the loaded weights (0: none yet).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Forgets the LSTM state: call at every episode start.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// The action (linear m/s, angular rad/s) for the observation written as a frame:
    /// `header` (previous action, bump flag, goal) and `body` (images, LiDAR).
    pub fn act(&mut self, header: &FrameHeader, body: &[u8]) -> Result<[f32; 2], NavPolicyError> {
        self.crop.headers[0] = *header;
        self.crop.valid[0] = 1;
        let view = self.layout.body(body);
        if let Some(rgb) = view.rgb() {
            self.crop.rgb.copy_from_slice(rgb);
        }
        if let Some(depth) = view.depth() {
            self.crop.depth.copy_from_slice(depth);
        }
        if let Some(mask) = view.mask() {
            self.crop.mask.copy_from_slice(mask);
        }
        if let Some(lidar) = view.lidar() {
            self.crop.lidar.copy_from_slice(bytemuck::cast_slice(lidar));
        }
        let input = NavInput::from_crops(&self.crop, &self.layout, &self.input, &self.device)?;
        let (features, state) = self.actor.enc.forward_with_state(&input, self.state.take());
        self.state = Some(state);
        let a = if self.deterministic {
            self.actor.head.mode(features)
        } else {
            let noise = standard_normals(&mut self.rng, 2);
            let noise = Tensor::<2>::from_data(TensorData::new(noise, [1, 2]), &self.device);
            self.actor.head.sample(features, noise).0
        };
        let a = a
            .into_data()
            .try_into_vec::<f32>()
            .map_err(|e| NavPolicyError::Record(format!("{e:?}")))?;
        Ok([
            a.first().copied().unwrap_or(0.0) * self.input.act_scale[0],
            a.get(1).copied().unwrap_or(0.0) * self.input.act_scale[1],
        ])
    }
}

/// The checkpoint a user means by `dir`: `dir` itself when it is a complete checkpoint,
/// else the newest complete one in `dir` or in `dir/learner/checkpoints` (a run directory).
pub fn resolve_checkpoint(dir: &std::path::Path) -> Option<std::path::PathBuf> {
    if CheckpointDir::new(dir).is_complete() {
        return Some(dir.to_path_buf());
    }
    latest_checkpoint(dir).ok().flatten().or_else(|| {
        latest_checkpoint(&RunDir::new(dir).checkpoints())
            .ok()
            .flatten()
    })
}

/// The actor's weights (encoder and head, as [`policy_to_bytes`] gives them) from a learner
/// checkpoint of a network of `spec`.
pub fn policy_bytes_from_checkpoint(
    spec: &NavNetSpec,
    ckpt: &std::path::Path,
) -> Result<Vec<u8>, NavPolicyError> {
    let device = Device::flex();
    let files = CheckpointDir::new(ckpt);
    let load = |what: std::path::PathBuf, e: burn::store::RecordError| {
        NavPolicyError::Record(format!("{}: {e}", what.display()))
    };
    let critic = SacCritic {
        enc: spec.encoder.init(&device),
        heads: TwinCriticConfig {
            hidden: spec.hidden.clone(),
            ..TwinCriticConfig::new(spec.encoder.lstm, 2)
        }
        .init(&device),
    }
    .try_load_file(files.critic())
    .map_err(|e| load(files.critic(), e))?;
    let actor = spec.actor(&device);
    let head = actor
        .head
        .try_load_file(files.actor())
        .map_err(|e| load(files.actor(), e))?;
    policy_to_bytes(&SacActor {
        enc: critic.enc,
        head,
    })
}
