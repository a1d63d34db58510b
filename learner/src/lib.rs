//! The sacnav learner: Soft Actor-Critic in burn, trained on crops that the replay's sampler
//! copies out of the shards (one upload per modality, no deserialisation).
//!
//! - [`Sac`]: twin critics with Polyak targets, a tanh-squashed Gaussian actor and a learned
//!   temperature over any [`Encoder`], trained by one backward pass per update;
//! - [`Transitions`] cut from a [`CropBatch`] with padding, truncation, terminal steps and an
//!   optional burn-in handled;
//! - the navigation networks ([`NavNetSpec`] from the config's `[learner]` table): the `small`
//!   preset for CPUs and the `paper` preset (a quarter-width [`ResNet`]-50 and an LSTM of 512)
//!   for GPUs, both initialised from the seed alone ([`reseed`]);
//! - crops sampled ahead on a thread ([`CropPrefetcher`]), checkpoints written whole
//!   ([`write_checkpoint`]), the actor's weights published to the collectors
//!   ([`WeightsPublisher`]) and run there one step at a time ([`NavPolicy`]);
//! - the reference check of the SAC code, the pendulum swing-up ([`train_pendulum`]), fed
//!   through the same store and sampler.
//!
//! The device is chosen by name at start-up ([`choose_device`]): `flex` (burn's CPU backend),
//! `wgpu` (burn's GPU backend, with the default feature `gpu`) or `auto`.
//!
//! ```no_run
//! use sacnav_learner::{PendulumTrainerConfig, select_device, train_pendulum};
//!
//! let device = select_device("flex").unwrap();
//! let config = PendulumTrainerConfig { steps: 5_000, ..Default::default() };
//! let report = train_pendulum(&config, "runs/pendulum".as_ref(), &device, |step, mean, _| {
//!     println!("{step}: {mean:.1}");
//! })
//! .unwrap();
//! println!("final mean return {:.1}", report.final_mean_return);
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod bottleneck;
mod checkpoint;
mod crop_prefetcher;
mod device;
mod encoder;
mod gaussian_actor;
mod mlp;
mod nav_encoder;
mod nav_input;
mod nav_net_spec;
mod nav_policy;
pub mod pendulum;
mod pendulum_trainer;
mod polyak;
mod resnet;
mod sac;
mod seeded_init;
mod transitions;
mod twin_critic;
mod weights_publisher;

pub use bottleneck::{Bottleneck, BottleneckConfig};
pub use checkpoint::{
    CheckpointError, complete_checkpoints, latest_checkpoint, remove_incomplete, write_checkpoint,
};
pub use crop_prefetcher::CropPrefetcher;
pub use device::{ChosenDevice, DeviceError, choose_device, select_device};
pub use encoder::{Encoder, EncoderInput, StateEncoder, StateInput};
pub use gaussian_actor::{GaussianActor, GaussianActorConfig};
pub use mlp::{Mlp, MlpConfig};
pub use nav_encoder::{
    ConvNet, ConvSpec, ImageNet, ImageTrunk, LidarNet, NavEncoder, NavEncoderConfig,
};
pub use nav_input::{NavInput, NavInputConfig, NavInputError};
pub use nav_net_spec::{NavBatchError, NavNetSpec};
pub use nav_policy::{
    NavPolicy, NavPolicyError, policy_bytes_from_checkpoint, policy_to_bytes, resolve_checkpoint,
};
pub use pendulum_trainer::{
    PendulumReport, PendulumTrainError, PendulumTrainerConfig, train_pendulum,
};
pub use polyak::polyak_update;
pub use resnet::{ResNet, ResNetConfig};
pub use sac::{Sac, SacActor, SacConfig, SacCritic, SacStats};
pub use sacnav_replay::{CropBatch, CropInfo, CropSampler, SampleError, SamplerStats};
pub use seeded_init::reseed;
pub use transitions::{TransitionError, Transitions, next_step_features};
pub use twin_critic::{TwinCritic, TwinCriticConfig};
pub use weights_publisher::{WeightsPublishError, WeightsPublisher};
