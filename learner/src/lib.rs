//! The sacnav learner: Soft Actor-Critic in burn, trained on crops that the replay's sampler
//! copies out of the shards (one upload per modality, no deserialisation).
//!
//! What exists: the SAC core ([`Sac`]: twin critics with Polyak targets, a tanh-squashed
//! Gaussian actor, a learned temperature) over MLPs, [`Transitions`] cut from a
//! [`CropBatch`] with padding, truncation and terminal steps handled, and the reference check
//! of it, the pendulum swing-up ([`train_pendulum`]), fed through the same store and sampler.
//! The recurrent image networks and the weights channel to the collectors are not built yet.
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

mod checkpoint;
mod crop_prefetcher;
mod device;
mod encoder;
mod gaussian_actor;
mod mlp;
mod nav_encoder;
mod nav_input;
mod nav_policy;
pub mod pendulum;
mod pendulum_trainer;
mod polyak;
mod sac;
mod transitions;
mod twin_critic;
mod weights_publisher;

pub use checkpoint::{
    CheckpointError, complete_checkpoints, latest_checkpoint, remove_incomplete, write_checkpoint,
};
pub use crop_prefetcher::CropPrefetcher;
pub use device::{DeviceError, select_device};
pub use encoder::{Encoder, EncoderInput, StateEncoder, StateInput};
pub use gaussian_actor::{GaussianActor, GaussianActorConfig};
pub use mlp::{Mlp, MlpConfig};
pub use nav_encoder::{ConvSpec, ImageNet, LidarNet, NavEncoder, NavEncoderConfig};
pub use nav_input::{NavInput, NavInputConfig, NavInputError};
pub use nav_policy::{
    NavNetSpec, NavPolicy, NavPolicyError, policy_bytes_from_checkpoint, policy_to_bytes,
    resolve_checkpoint,
};
pub use pendulum_trainer::{
    PendulumReport, PendulumTrainError, PendulumTrainerConfig, train_pendulum,
};
pub use polyak::polyak_update;
pub use sac::{Sac, SacActor, SacConfig, SacCritic, SacStats};
pub use sacnav_replay::{CropBatch, CropInfo, CropSampler, SampleError, SamplerStats};
pub use transitions::{TransitionError, Transitions, next_step_features};
pub use twin_critic::{TwinCritic, TwinCriticConfig};
pub use weights_publisher::{WeightsPublishError, WeightsPublisher};
