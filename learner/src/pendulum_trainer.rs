//! SAC on the pendulum through the replay store and the crop sampler: each step's frame is
//! written into the store's shards like a collector's, and every update trains on crops that
//! the sampler copies out of them.

use std::path::Path;
use std::time::Instant;

use burn::tensor::{Device, Tensor, TensorData};
use sacnav_shared::{
    ActionBound, Config, ConfigError, CropBatch, FrameFlags, FrameHeader, SplitMix64,
    frame_checksum,
};
use sacnav_store::{
    CropSampler, OpenUnroll, SampleError, ShardStore, StoreOpenError, StoreWriteError,
};
use serde::Serialize;

use crate::pendulum::{MAX_TORQUE, OBS_DIM, Pendulum};
use crate::sac::{Sac, SacConfig, SacStats};
use crate::transitions::{TransitionError, Transitions};
use sacnav_policy::StateInput;

/// The pendulum's one action component, the torque.
const TORQUE: ActionBound = ActionBound::symmetric(MAX_TORQUE);

/// Episodes the reported mean return is taken over.
const RETURN_WINDOW: usize = 10;

/// Settings of a pendulum run.
#[derive(Debug, Clone, PartialEq)]
pub struct PendulumTrainerConfig {
    /// Environment steps.
    pub steps: u64,
    /// Steps of uniformly random actions before updates start.
    pub learning_starts: u64,
    /// Updates per environment step once learning started.
    pub updates_per_step: u32,
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop (each gives up to this many transitions).
    pub crop_len: usize,
    /// Seed of the environment, the networks and the sampler.
    pub seed: u64,
    /// SAC settings.
    pub sac: SacConfig,
}

impl Default for PendulumTrainerConfig {
    fn default() -> Self {
        Self {
            steps: 20_000,
            learning_starts: 1_000,
            updates_per_step: 1,
            batch: 16,
            crop_len: 16,
            seed: 0,
            sac: SacConfig::default(),
        }
    }
}

/// Why a pendulum run failed.
#[derive(Debug, thiserror::Error)]
pub enum PendulumTrainError {
    /// The store's configuration was refused.
    #[error("store configuration: {0}")]
    Config(#[from] ConfigError),
    /// The store could not be created or mapped.
    #[error(transparent)]
    Open(#[from] StoreOpenError),
    /// A frame could not be stored.
    #[error(transparent)]
    Write(#[from] StoreWriteError),
    /// Sampling failed.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// Crops could not become transitions.
    #[error(transparent)]
    Transitions(#[from] TransitionError),
}

/// The outcome of a pendulum run.
#[derive(Debug, Clone, Serialize)]
pub struct PendulumReport {
    /// Environment steps taken.
    pub steps: u64,
    /// SAC updates done.
    pub updates: u64,
    /// Mean return of the last 10 episodes.
    pub final_mean_return: f32,
    /// `[step, mean return of the last 10 episodes]` after every episode.
    pub curve: Vec<(u64, f32)>,
    /// Return of every episode.
    pub returns: Vec<f32>,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Updates per second of wall time after learning started.
    pub updates_per_s: f64,
    /// The last update's figures.
    pub last_update: SacStats,
}

/// The store layout of pendulum frames: no images, no LiDAR, a 3-float state.
fn store_config(crop_len: usize, batch: usize) -> Result<Config, ConfigError> {
    let text = format!(
        "[layout]\nrgb = false\ndepth = false\nmask = false\nlidar = false\nstate = {OBS_DIM}\n\
         [replay]\nstorage = \"dir\"\ncapacity_mib = 16\nshard_count = 1\nmax_unroll = 100\n\
         [sampler]\ncrop_len = {crop_len}\nbatch = {batch}\n"
    );
    Config::from_toml(&text, "pendulum store")
}

/// Trains SAC on the pendulum with its replay store in `dir` (created; it must not hold
/// another run's store) on `device`; `progress(step, mean_return, last_update)` is called after
/// every episode.
pub fn train_pendulum(
    config: &PendulumTrainerConfig,
    dir: &Path,
    device: &Device,
    mut progress: impl FnMut(u64, f32, &SacStats),
) -> Result<PendulumReport, PendulumTrainError> {
    let store_cfg = store_config(config.crop_len, config.batch)?;
    std::fs::create_dir_all(dir).map_err(|e| StoreOpenError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let (mut store, _) = ShardStore::open_dir(dir, &store_cfg)?;
    let layout = store_cfg.layout.clone();
    let max_unroll = store_cfg.replay.max_unroll;
    let mut sampler = CropSampler::open_dir(dir, Some(&layout), config.seed ^ 0x5A3B)?;
    let mut crops = CropBatch::new(&layout, config.batch, config.crop_len);
    let mut sac = Sac::for_states(config.sac.clone(), OBS_DIM, 1, device, config.seed);
    let inner = sac.device().clone().inner();
    let mut policy = sac.policy();
    let mut env = Pendulum::new(config.seed);
    let mut rng = SplitMix64::new(config.seed ^ 0xAC7);
    let mut body = vec![0u8; layout.body_bytes()];

    let started = Instant::now();
    let mut learning_since: Option<Instant> = None;
    let (mut episode, mut episode_return) = (0u64, 0.0f32);
    let mut unroll = OpenUnroll::new(0, episode, 0);
    let mut returns = Vec::new();
    let mut curve = Vec::new();
    let mut last = SacStats::default();
    for step in 0..config.steps {
        let obs = env.observation();
        let action = if step < config.learning_starts {
            rng.unit_f32() * 2.0 - 1.0
        } else {
            let o = Tensor::<2>::from_data(TensorData::new(obs.to_vec(), [1, OBS_DIM]), &inner);
            let noise = sac.noise(1, &inner);
            let (a, _) = policy.sample(&StateInput { obs: o }, noise);
            a.into_scalar::<f32>()
        };
        let torque = TORQUE.to_env(action);
        let out = env.step(torque);
        episode_return += out.reward;

        let mut header = FrameHeader::new(&layout);
        header.episode_id = episode;
        header.step = env.steps() - 1;
        header.action = [torque, 0.0];
        header.reward = out.reward;
        let mut flags = 0;
        if header.step == 0 {
            flags |= FrameFlags::EPISODE_START;
        }
        if out.truncated {
            flags |= FrameFlags::TRUNCATED;
        }
        header.flags = flags;
        if let Some(state) = layout.body_mut(&mut body).state_mut() {
            state.copy_from_slice(&obs);
        }
        header.checksum = frame_checksum(&header, &body);
        store.push_frame(&mut unroll, &header, &body)?;
        if out.truncated || unroll.len() >= max_unroll {
            let next_step = if out.truncated { 0 } else { env.steps() };
            let next_episode = episode + u64::from(out.truncated);
            let full = std::mem::replace(&mut unroll, OpenUnroll::new(0, next_episode, next_step));
            store.commit(full, 0);
        }
        if out.truncated {
            returns.push(episode_return);
            let window = &returns[returns.len().saturating_sub(RETURN_WINDOW)..];
            let mean = window.iter().sum::<f32>() / window.len() as f32;
            curve.push((step + 1, mean));
            progress(step + 1, mean, &last);
            episode += 1;
            episode_return = 0.0;
            env.reset();
        }

        if step + 1 >= config.learning_starts {
            learning_since.get_or_insert_with(Instant::now);
            for _ in 0..config.updates_per_step {
                sampler.sample(&mut crops)?;
                let batch = Transitions::from_crops(&crops, &[TORQUE], sac.device())?;
                last = sac.update(&batch);
            }
            policy = sac.policy();
        }
    }
    let final_mean_return = curve.last().map_or(f32::NAN, |c| c.1);
    let learn_secs = learning_since.map_or(0.0, |t| t.elapsed().as_secs_f64());
    Ok(PendulumReport {
        steps: config.steps,
        updates: sac.updates(),
        final_mean_return,
        curve,
        returns,
        seconds: started.elapsed().as_secs_f64(),
        updates_per_s: sac.updates() as f64 / learn_secs.max(1e-9),
        last_update: last,
    })
}
