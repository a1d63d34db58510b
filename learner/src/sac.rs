//! Soft Actor-Critic: twin critics with Polyak-averaged targets, a squashed Gaussian actor and
//! a learned entropy temperature.

use burn::module::{Module, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use std::path::{Path, PathBuf};

use sacnav_shared::{LearnerConfig, SplitMix64, mix64};

use sacnav_policy::{
    Encoder, EncoderInput, FusedAdam, GaussianActor, GaussianActorConfig, SacActor, SacCritic,
    StateEncoder, TwinCriticConfig, standard_normals,
};
use sacnav_shared::{CheckpointDir, CheckpointError};

use crate::n_step::n_step_targets;
use crate::polyak::polyak_update;

use crate::transitions::{Transitions, next_step_features};

/// SAC hyper-parameters (the paper's: γ = 0.99, τ = 0.005, Adam at 3.16e-4, target entropy
/// −|A|).
#[derive(Debug, Clone, PartialEq)]
pub struct SacConfig {
    /// Discount.
    pub gamma: f32,
    /// Steps of reward the critic target sums before it bootstraps (1: the one-step target).
    pub n_step: usize,
    /// Polyak step of the target critics, every update.
    pub tau: f32,
    /// Adam learning rate of the actor, the critics and the temperature.
    pub lr: f64,
    /// Initial entropy temperature α.
    pub initial_alpha: f32,
    /// Target entropy (default −|A|).
    pub target_entropy: Option<f32>,
    /// Hidden layer widths of the actor and of each critic.
    pub hidden: Vec<usize>,
}

impl SacConfig {
    /// The hyper-parameters of a `[learner]` table, with heads of `hidden` widths.
    pub fn from_learner(lc: &LearnerConfig, hidden: Vec<usize>) -> Self {
        Self {
            gamma: lc.gamma,
            n_step: lc.n_step,
            tau: lc.tau,
            lr: lc.lr,
            initial_alpha: lc.initial_alpha,
            target_entropy: Some(lc.target_entropy),
            hidden,
        }
    }
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            n_step: 1,
            tau: 0.005,
            lr: 3.16e-4,
            initial_alpha: 1.0,
            target_entropy: None,
            hidden: vec![256, 256],
        }
    }
}

/// What one update measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SacStats {
    /// Mean squared Bellman error of the two critics (summed).
    pub critic_loss: f32,
    /// Actor loss, `E[α log π − min Q]`.
    pub actor_loss: f32,
    /// Temperature loss.
    pub alpha_loss: f32,
    /// α before the update.
    pub alpha: f32,
    /// Policy entropy estimate, `−E[log π]`.
    pub entropy: f32,
    /// Mean of `Q₁` on the batch.
    pub q_mean: f32,
    /// Transitions with weight.
    pub transitions: f32,
}

/// The entropy temperature, learned as `log α`.
#[derive(Module, Debug)]
struct Temperature {
    log_alpha: Param<Tensor<1>>,
}

/// A SAC learner: one encoder (with the LSTM) whose features feed the actor head and the twin
/// critic heads, trained by the critic loss alone (the actor sees its features detached); a
/// Polyak-averaged copy of encoder and critic heads gives the targets. Networks live on an
/// autodiff device, the target copy on its inner device.
pub struct Sac<E: Encoder> {
    config: SacConfig,
    act_dim: usize,
    target_entropy: f32,
    device: Device,
    actor: GaussianActor,
    critic: SacCritic<E>,
    target: SacCritic<E>,
    temperature: Temperature,
    actor_opt: ModuleOptimizer,
    critic_opt: ModuleOptimizer,
    alpha_opt: ModuleOptimizer,
    rng: SplitMix64,
    updates: u64,
}

impl<E: Encoder> std::fmt::Debug for Sac<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sac")
            .field("config", &self.config)
            .field("device", &self.device)
            .field("updates", &self.updates)
            .finish_non_exhaustive()
    }
}

impl Sac<StateEncoder> {
    /// The MLP variant: the heads read `obs_dim`-float state vectors directly.
    pub fn for_states(
        config: SacConfig,
        obs_dim: usize,
        act_dim: usize,
        device: &Device,
        seed: u64,
    ) -> Self {
        Self::new(config, act_dim, device, seed, |_, _| {
            StateEncoder::new(obs_dim)
        })
    }
}

impl<E: Encoder> Sac<E> {
    /// A learner for `act_dim` action dimensions on `device` (made an autodiff device), its
    /// encoder made by `encoder(device, seed)` and the heads initialised from `seed`.
    pub fn new(
        config: SacConfig,
        act_dim: usize,
        device: &Device,
        seed: u64,
        encoder: impl Fn(&Device, u64) -> E,
    ) -> Self {
        let device = device.clone().autodiff();
        let enc = encoder(&device, mix64(seed ^ 0xE7C0_0001));
        let mut actor_cfg = GaussianActorConfig::new(enc.features(), act_dim);
        actor_cfg.hidden = config.hidden.clone();
        let mut critic_cfg = TwinCriticConfig::new(enc.features(), act_dim);
        critic_cfg.hidden = config.hidden.clone();
        let actor = actor_cfg.init_seeded(&device, mix64(seed ^ 0xAC70));
        let critic = SacCritic {
            enc,
            heads: critic_cfg.init_seeded(&device, mix64(seed ^ 0xC417)),
        };
        let target = critic.valid();
        let temperature = Temperature {
            log_alpha: Param::from_tensor(Tensor::from_data(
                TensorData::new(vec![config.initial_alpha.max(1e-8).ln()], [1]),
                &device,
            )),
        };
        // burn's Adam, each step one pass per tensor on the CPU (the same record format).
        let adam = || ModuleOptimizer::from(FusedAdam::default());
        Self {
            target_entropy: config.target_entropy.unwrap_or(-(act_dim as f32)),
            config,
            act_dim,
            device,
            actor,
            critic,
            target,
            temperature,
            actor_opt: adam(),
            critic_opt: adam(),
            alpha_opt: adam(),
            rng: SplitMix64::new(seed ^ 0x5AC0_0000_0000_0001),
            updates: 0,
        }
    }

    /// The device the networks train on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Trained parameters: the encoder, the critic heads and the actor head (the target copy
    /// not counted).
    pub fn num_params(&self) -> usize {
        self.critic.num_params() + self.actor.num_params()
    }

    /// The current entropy temperature α.
    pub fn alpha(&self) -> f32 {
        self.temperature.log_alpha.val().exp().into_scalar::<f32>()
    }

    /// The actor (the encoder and the actor head) without autodiff, for acting.
    pub fn policy(&self) -> SacActor<E> {
        SacActor {
            enc: self.critic.enc.valid(),
            head: self.actor.valid(),
        }
    }

    /// Standard normal noise `[n, act]` from the learner's own generator.
    pub fn noise(&mut self, n: usize, device: &Device) -> Tensor<2> {
        let v = standard_normals(&mut self.rng, n * self.act_dim);
        Tensor::from_data(TensorData::new(v, [n, self.act_dim]), device)
    }

    /// One SAC update on `batch` (made on [`Sac::device`]): the critic, actor and temperature
    /// losses from one forward pass of each encoder, one backward pass, one Adam step each,
    /// then the Polyak step of the targets.
    pub fn update(&mut self, batch: &Transitions<E::Input>) -> SacStats {
        let n = batch.len();
        let (b, t) = (batch.batch, batch.crop_len);
        let inner = self.device.clone().inner();
        let ws = batch.weight_sum.max(1.0);
        let log_alpha = self.temperature.log_alpha.val();
        let alpha = log_alpha.clone().exp().into_scalar::<f32>();

        // Features of every step: the encoder's with gradients (for the critic loss), the
        // target copy's without; the actor reads the encoder's features detached.
        let input = batch.input.inner();
        let critic_features = self.critic.enc.forward(&batch.input);
        let actor_features = critic_features.clone().detach();
        let target_features = self.target.enc.forward(&input);

        // Bellman target, without gradients: with v = min Q̄(o′, a′) − α log π(a′|o′),
        // a′ ~ π(·|o′), y = r + γ (1 − done) v at one step, n-step as `n_step_targets` says.
        let next_actor = next_step_features(actor_features.clone().detach().inner(), b, t);
        let next_noise = self.noise(n, &inner);
        let (next_act, next_logp) = self.actor.valid().sample(next_actor, next_noise);
        let next_target = next_step_features(target_features, b, t);
        let (t1, t2) = self.target.heads.forward(next_target, next_act);
        let soft = t1.min_pair(t2) - next_logp.mul_scalar(alpha);
        let y = n_step_targets(
            batch.reward.clone().inner(),
            batch.not_done.clone().inner(),
            batch.cont.clone().inner(),
            soft,
            (self.config.gamma, self.config.n_step),
            (b, t),
        );
        let y = Tensor::from_inner(y);

        // Critics: the squared Bellman errors of both.
        let (q1, q2) = self
            .critic
            .heads
            .forward(critic_features.clone(), batch.act.clone());
        let q_mean = (q1.clone() * batch.weight.clone())
            .sum()
            .into_scalar::<f32>()
            / ws;
        let critic_loss = ((q1 - y.clone()).square() + (q2 - y).square())
            .mul(batch.weight.clone())
            .sum()
            .mul_scalar(1.0 / ws);

        // Actor: E[α log π(a|o) − min Q(o, a)], a reparameterised; the critics are constants
        // here (frozen heads, detached features): only the action carries gradients.
        let noise = self.noise(n, &self.device.clone());
        let (act, logp) = self.actor.sample(actor_features, noise);
        let frozen = self.critic.heads.clone().no_grad();
        let (p1, p2) = frozen.forward(critic_features.detach(), act);
        let actor_loss = (logp.clone().mul_scalar(alpha) - p1.min_pair(p2))
            .mul(batch.weight.clone())
            .sum()
            .mul_scalar(1.0 / ws);

        // Temperature: −E[log α (log π + H̄)].
        let logp = logp.detach();
        let entropy = -(logp.clone() * batch.weight.clone())
            .sum()
            .into_scalar::<f32>()
            / ws;
        let alpha_loss = (log_alpha.reshape([1, 1]) * logp.add_scalar(self.target_entropy))
            .mul(batch.weight.clone())
            .sum()
            .mul_scalar(-1.0 / ws);

        // The three losses share no parameters: one backward pass gives each its gradients.
        let critic_loss_value = critic_loss.clone().into_scalar::<f32>();
        let actor_loss_value = actor_loss.clone().into_scalar::<f32>();
        let alpha_loss_value = alpha_loss.clone().into_scalar::<f32>();
        let mut grads = (critic_loss + actor_loss + alpha_loss).backward();
        let critic_grads = GradientsParams::from_module(&mut grads, &self.critic);
        let actor_grads = GradientsParams::from_module(&mut grads, &self.actor);
        let alpha_grads = GradientsParams::from_module(&mut grads, &self.temperature);
        let lr = self.config.lr;
        self.critic = self.critic_opt.step(lr, self.critic.clone(), critic_grads);
        self.actor = self.actor_opt.step(lr, self.actor.clone(), actor_grads);
        self.temperature = self
            .alpha_opt
            .step(lr, self.temperature.clone(), alpha_grads);

        self.target = polyak_update(self.target.clone(), &self.critic.valid(), self.config.tau);
        self.updates += 1;
        SacStats {
            critic_loss: critic_loss_value,
            actor_loss: actor_loss_value,
            alpha_loss: alpha_loss_value,
            alpha,
            entropy,
            q_mean,
            transitions: batch.weight_sum,
        }
    }

    /// Writes every network, the target copy, the temperature, the three optimizers' states
    /// and the counters into `dir` (burn records, `.bpk`, and `sac.json`).
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        let record = |path: PathBuf, r: Result<(), burn::store::RecordError>| {
            r.map_err(|e| CheckpointError::Record {
                path,
                message: e.to_string(),
            })
        };
        let ckpt = CheckpointDir::new(dir);
        let p = |name: &str| ckpt.record(name);
        record(p("critic"), self.critic.clone().save_file(p("critic")))?;
        record(p("actor"), self.actor.clone().save_file(p("actor")))?;
        record(p("target"), self.target.clone().save_file(p("target")))?;
        record(
            p("temperature"),
            self.temperature.clone().save_file(p("temperature")),
        )?;
        record(p("critic_opt"), self.critic_opt.save(p("critic_opt")))?;
        record(p("actor_opt"), self.actor_opt.save(p("actor_opt")))?;
        record(p("alpha_opt"), self.alpha_opt.save(p("alpha_opt")))?;
        let state = serde_json::json!({
            "updates": self.updates,
            "rng": self.rng.state(),
        });
        std::fs::write(ckpt.sac_state(), state.to_string()).map_err(|source| CheckpointError::Io {
            path: ckpt.sac_state(),
            source,
        })
    }

    /// Loads what [`Sac::save`] wrote in `dir` into this learner (built with the same
    /// configuration and encoder shape). The files are read as they are: check a checkpoint
    /// directory with [`CheckpointDir::verify`] first, as `--resume` does.
    pub fn load(mut self, dir: &Path) -> Result<Self, CheckpointError> {
        let ckpt = CheckpointDir::new(dir);
        let p = |name: &str| ckpt.record(name);
        let record = |name: &str| {
            let path = p(name);
            move |e: burn::store::RecordError| CheckpointError::Record {
                path,
                message: e.to_string(),
            }
        };
        self.critic = self
            .critic
            .try_load_file(p("critic"))
            .map_err(record("critic"))?;
        self.actor = self
            .actor
            .try_load_file(p("actor"))
            .map_err(record("actor"))?;
        self.target = self
            .target
            .try_load_file(p("target"))
            .map_err(record("target"))?;
        self.temperature = self
            .temperature
            .try_load_file(p("temperature"))
            .map_err(record("temperature"))?;
        self.critic_opt = self
            .critic_opt
            .load(p("critic_opt"))
            .map_err(record("critic_opt"))?;
        self.actor_opt = self
            .actor_opt
            .load(p("actor_opt"))
            .map_err(record("actor_opt"))?;
        self.alpha_opt = self
            .alpha_opt
            .load(p("alpha_opt"))
            .map_err(record("alpha_opt"))?;
        let path = ckpt.sac_state();
        let bad = |message: String| CheckpointError::State {
            path: path.clone(),
            message,
        };
        let text = std::fs::read_to_string(&path).map_err(|source| CheckpointError::Io {
            path: path.clone(),
            source,
        })?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let (Some(updates), Some(rng)) = (v["updates"].as_u64(), v["rng"].as_u64()) else {
            return Err(bad("needs \"updates\" and \"rng\"".into()));
        };
        self.updates = updates;
        self.rng = SplitMix64::new(rng);
        Ok(self)
    }
}
