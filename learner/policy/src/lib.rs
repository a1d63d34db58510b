//! The sacnav navigation networks and their CPU inference, shared by the learner (which trains
//! them), the collectors (which act with the newest published weights) and the evaluator
//! (which runs a checkpoint's actor):
//!
//! - [`NavInput`]: a crop batch's observations as tensors (images pooled and stacked, LiDAR,
//!   previous action, bump bit, goal one-hot);
//! - [`NavEncoder`]: the embedders summed and an LSTM along each crop, in two presets (`small`
//!   for CPUs, `paper`: a quarter-width [`ResNet`]-50 and an LSTM of 512), described by a
//!   [`NavNetSpec`] built from the config; every weight drawn from the seed alone ([`reseed`]);
//! - [`SacActor`] and [`SacCritic`]: an encoder with a [`GaussianActor`] or [`TwinCritic`]
//!   head;
//! - kernels of their own on burn's CPU backend, forward and backward, where burn's
//!   operations are slow for these sizes: [`lstm_sequence`] (the LSTM over whole crops) and
//!   [`TapConv`] (a convolution as its windows gathered into rows, times the weights);
//! - [`NavPolicy`] steps an actor through an episode one frame at a time and loads published
//!   weights; [`FramePolicy`] runs it on a one-thread pool over a scratch frame.
//!
//! The crate builds burn's CPU backend (`flex`) only; the learner adds the GPU backend.
//!
//! ```
//! use sacnav_policy::{FramePolicy, NavNetSpec};
//! use sacnav_shared::{Config, FrameFlags, FrameHeader};
//!
//! let config = Config::load(None).unwrap();
//! let spec = NavNetSpec::from_config(&config);
//! let mut policy = FramePolicy::new(&spec, &config, 7).unwrap();
//! let action = policy
//!     .act_with(|header: &mut FrameHeader, _body: &mut [u8]| {
//!         *header = FrameHeader::new(&config.layout);
//!         header.flags = FrameFlags::EPISODE_START;
//!         Ok::<_, sacnav_policy::NavPolicyError>(true)
//!     })
//!     .unwrap()
//!     .unwrap();
//! assert!(action[0].abs() <= config.sim.max_linear && action[1].abs() <= config.sim.max_angular);
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod act_window;
mod bottleneck;
mod encoder;
mod flex_path;
mod frame_policy;
mod fused_adam;
mod gaussian_actor;
mod lerp;
mod lstm_sequence;
mod mlp;
mod nav_encoder;
mod nav_input;
mod nav_net_spec;
mod nav_policy;
mod observed_steps;
mod patches;
mod resnet;
mod sac_actor;
mod seeded_init;
mod tap_conv;
mod tap_index;
mod tap_product;
mod twin_critic;

pub use bottleneck::{Bottleneck, BottleneckConfig};
pub use encoder::{Encoder, EncoderInput, StateEncoder, StateInput};
pub use frame_policy::{FramePolicy, FramePolicyError};
pub use fused_adam::FusedAdam;
pub use gaussian_actor::{GaussianActor, GaussianActorConfig, standard_normals};
pub use lerp::lerp;
pub use lstm_sequence::lstm_sequence;
pub use mlp::{Mlp, MlpConfig};
pub use nav_encoder::{
    ConvNet, ConvSpec, ImageNet, ImageTrunk, LidarNet, NavEncoder, NavEncoderConfig,
};
pub use nav_input::{NavInput, NavInputConfig, NavInputError};
pub use nav_net_spec::NavNetSpec;
pub use nav_policy::{
    NavPolicy, NavPolicyError, policy_bytes_from_checkpoint, policy_to_bytes, resolve_checkpoint,
};
pub use observed_steps::{LaneFrames, ObservedSteps};
pub use patches::Patches;
pub use resnet::{ResNet, ResNetConfig};
pub use sac_actor::{SacActor, SacCritic};
pub use seeded_init::reseed;
pub use tap_conv::{TapConv, TapConvConfig};
pub use tap_index::TapIndex;
pub use twin_critic::{TwinCritic, TwinCriticConfig};
