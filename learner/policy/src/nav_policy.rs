//! The learned navigation policy as collectors run it: one step at a time for each of a
//! collector's environments ("lanes") in one batched pass on burn's CPU backend, an LSTM state
//! per lane carried through its episode (or, with `learner.act_window`, the LSTM run over each
//! episode's last steps), weights loaded from published blobs.

use burn::module::Module;
use burn::nn::LstmState;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use sacnav_shared::{CheckpointDir, Config, FrameHeader, RunDir, SplitMix64, latest_checkpoint};

use crate::act_window::ActWindow;
use crate::gaussian_actor::standard_normals;
use crate::nav_encoder::NavEncoder;
use crate::nav_input::{NavInput, NavInputConfig, NavInputError};
use crate::nav_net_spec::NavNetSpec;
use crate::observed_steps::LaneFrames;
use crate::sac_actor::{SacActor, SacCritic};
use crate::twin_critic::TwinCriticConfig;

/// Why a policy blob or an observation was refused.
#[derive(Debug, thiserror::Error)]
pub enum NavPolicyError {
    /// The blob is not a record of this network.
    #[error("policy weights: {0}")]
    Record(String),
    /// The checkpoint is damaged or unreadable.
    #[error(transparent)]
    Checkpoint(#[from] sacnav_shared::CheckpointError),
    /// The observation cannot be read.
    #[error(transparent)]
    Input(#[from] NavInputError),
    /// A step brought observations for another number of lanes than the policy has.
    #[error("the policy steps {lanes} lanes, it was given {given} observations")]
    Lanes {
        /// The policy's lanes.
        lanes: usize,
        /// Observations given.
        given: usize,
    },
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

/// A stochastic policy stepping `lanes` episodes at once, each with its own LSTM state.
#[derive(Debug)]
pub struct NavPolicy {
    actor: SacActor<NavEncoder>,
    input: NavInputConfig,
    layout: sacnav_shared::FrameLayout,
    device: Device,
    /// `[lanes, lstm]` cell and hidden state after the last step (`None`: all zero).
    state: Option<LstmState<2>>,
    /// Per lane: 1 to carry its state into the next step, 0 to start it from zero.
    keep: Vec<f32>,
    /// `learner.act_window` > 0: each lane's last steps, which the LSTM reads from a zero
    /// state once its episode is longer.
    window: Option<ActWindow>,
    rng: SplitMix64,
    version: u64,
    deterministic: bool,
}

impl NavPolicy {
    /// A one-lane policy of `spec` for frames of `config`'s layout, on `device`, its sampling
    /// noise seeded by `seed`; its weights stay at their initial values until
    /// [`NavPolicy::load`].
    pub fn new(spec: &NavNetSpec, config: &Config, device: &Device, seed: u64) -> Self {
        Self::with_lanes(spec, config, device, seed, 1)
    }

    /// A policy that steps `lanes` (at least 1) episodes together.
    pub fn with_lanes(
        spec: &NavNetSpec,
        config: &Config,
        device: &Device,
        seed: u64,
        lanes: usize,
    ) -> Self {
        let lanes = lanes.max(1);
        Self {
            actor: spec.actor(device),
            input: spec.encoder.input.clone(),
            layout: config.layout.clone(),
            device: device.clone(),
            state: None,
            keep: vec![1.0; lanes],
            window: (config.learner.act_window > 0)
                .then(|| ActWindow::new(config.learner.act_window, lanes)),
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

    /// Lanes stepped together.
    pub fn lanes(&self) -> usize {
        self.keep.len()
    }

    /// Forgets every lane's LSTM state.
    pub fn reset(&mut self) {
        self.state = None;
        self.keep.fill(1.0);
        if let Some(w) = &mut self.window {
            w.reset();
        }
    }

    /// Forgets lane `lane`'s LSTM state before its next step: call when its episode starts.
    /// Out-of-range lanes are ignored.
    pub fn reset_lane(&mut self, lane: usize) {
        if let Some(k) = self.keep.get_mut(lane) {
            *k = 0.0;
        }
        if let Some(w) = &mut self.window {
            w.reset_lane(lane);
        }
    }

    /// The action (linear m/s, angular rad/s) of a one-lane policy for the observation written
    /// as a frame: `header` (previous action, bump flag, goal) and `body` (images, LiDAR).
    pub fn act(&mut self, header: &FrameHeader, body: &[u8]) -> Result<[f32; 2], NavPolicyError> {
        let actions = self.act_lanes(&[(header, body)])?;
        Ok(actions.first().copied().unwrap_or([0.0; 2]))
    }

    /// One step of every lane in one forward pass: `frames[k]` is lane `k`'s observation
    /// (header and body, as for [`NavPolicy::act`]); gives lane `k`'s action at `[k]`.
    pub fn act_lanes(
        &mut self,
        frames: &[(&FrameHeader, &[u8])],
    ) -> Result<Vec<[f32; 2]>, NavPolicyError> {
        let lanes = self.lanes();
        if frames.len() != lanes {
            return Err(NavPolicyError::Lanes {
                lanes,
                given: frames.len(),
            });
        }
        // Read where the frames lie (a collector's loaned samples), uploaded once.
        let steps = LaneFrames::new(&self.layout, frames);
        let input =
            NavInput::from_steps(&steps, (lanes, 1), &self.layout, &self.input, &self.device)?;
        let state = self.state.take().map(|s| self.restart_lanes(s));
        self.keep.fill(1.0);
        let (features, state) = match self.window.is_some() {
            false => self.actor.enc.forward_with_state(&input, state),
            true => self.windowed(&input, state)?,
        };
        self.state = Some(state);
        let a = if self.deterministic {
            self.actor.head.mode(features)
        } else {
            let noise = standard_normals(&mut self.rng, 2 * lanes);
            let noise = Tensor::<2>::from_data(TensorData::new(noise, [lanes, 2]), &self.device);
            self.actor.head.sample(features, noise).0
        };
        let a = a
            .into_data()
            .try_into_vec::<f32>()
            .map_err(|e| NavPolicyError::Record(format!("{e:?}")))?;
        Ok((0..lanes)
            .map(|k| {
                let [linear, angular] = self.input.actions;
                [
                    linear.to_env(a.get(2 * k).copied().unwrap_or(0.0)),
                    angular.to_env(a.get(2 * k + 1).copied().unwrap_or(0.0)),
                ]
            })
            .collect())
    }

    /// One step of every lane with an acting window: the LSTM carries each lane's state as
    /// usual, and a lane whose episode is longer than the window takes instead the LSTM's
    /// output over its window's steps from a zero state.
    fn windowed(
        &mut self,
        input: &NavInput,
        state: Option<LstmState<2>>,
    ) -> Result<(Tensor<2>, LstmState<2>), NavPolicyError> {
        let enc = &self.actor.enc;
        let e = enc.embed(input);
        let [lanes, width] = e.dims();
        let (out, state) = enc.recur(e.clone().reshape([lanes, 1, width]), state);
        let [_, _, h] = out.dims();
        let features = out.reshape([lanes, h]);
        let Some(window) = self.window.as_mut() else {
            return Ok((features, state));
        };
        let data = |t: Tensor<2>| {
            t.into_data()
                .try_into_vec::<f32>()
                .map_err(|e| NavPolicyError::Record(format!("{e:?}")))
        };
        let long = window.push(&data(e)?, width);
        if long.is_empty() {
            return Ok((features, state));
        }
        let (m, len) = (long.len(), window.len());
        let x = TensorData::new(window.windows(&long), [m, len, width]);
        let (seq, _) = enc.recur(Tensor::from_data(x, &self.device), None);
        let last = data(seq.narrow(1, len - 1, 1).reshape([m, h]))?;
        let mut f = data(features)?;
        for (row, &lane) in last.chunks_exact(h).zip(&long) {
            f[lane * h..(lane + 1) * h].copy_from_slice(row);
        }
        let features = Tensor::from_data(TensorData::new(f, [lanes, h]), &self.device);
        Ok((features, state))
    }

    /// `state` with the rows of the lanes marked for a restart set to zero.
    fn restart_lanes(&self, state: LstmState<2>) -> LstmState<2> {
        if self.keep.iter().all(|&k| k == 1.0) {
            return state;
        }
        let [lanes, width] = state.cell.dims();
        let mask: Vec<f32> = self
            .keep
            .iter()
            .flat_map(|&k| std::iter::repeat_n(k, width))
            .collect();
        let mask = Tensor::<2>::from_data(TensorData::new(mask, [lanes, width]), &self.device);
        LstmState::new(state.cell * mask.clone(), state.hidden * mask)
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
/// checkpoint of a network of `spec`, once its files have matched their checksums.
pub fn policy_bytes_from_checkpoint(
    spec: &NavNetSpec,
    ckpt: &std::path::Path,
) -> Result<Vec<u8>, NavPolicyError> {
    let device = Device::flex();
    let files = CheckpointDir::new(ckpt);
    files.verify()?;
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
