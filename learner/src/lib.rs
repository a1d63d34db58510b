//! The sacnav learner: Soft Actor-Critic in burn, trained on crops that the replay's sampler
//! copies out of the shards (one upload per modality, no deserialisation).
//!
//! - [`Sac`]: twin critics with Polyak targets, a tanh-squashed Gaussian actor and a learned
//!   temperature over any encoder, trained by one backward pass per update;
//! - [`Transitions`] cut from a crop batch with padding, truncation, terminal steps and an
//!   optional burn-in handled;
//! - the navigation networks of the `sacnav-policy` crate, trained through [`NavTraining`];
//! - the training loop on a live replay ([`TrainRun`]): crops sampled ahead on a thread
//!   ([`CropPrefetcher`]), metrics as [`TrainMetrics`] lines, checkpoints written whole, the
//!   actor's weights published to the collectors ([`sacnav_shared::WeightsPublisher`]);
//! - update timing of a preset ([`bench_updates`]);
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

mod crop_prefetcher;
mod device;
mod learner_start;
mod n_step;
mod nav_training;
pub mod pendulum;
mod pendulum_trainer;
mod policy_server;
mod polyak;
mod sac;
mod train_metrics;
mod train_run;
mod transitions;
mod untrained_checkpoint;
mod update_bench;
mod update_bench_args;

pub use crop_prefetcher::CropPrefetcher;
pub use device::{ChosenDevice, DeviceError, choose_device, select_device};
pub use learner_start::LearnerStart;
pub use n_step::n_step_targets;
pub use nav_training::{NavBatchError, NavTraining};

pub use pendulum_trainer::{
    PendulumReport, PendulumTrainError, PendulumTrainerConfig, train_pendulum,
};
pub use policy_server::{PublishArgs, PublishPolicyError, PublishSummary, publish_policy};
pub use polyak::polyak_update;
pub use sac::{Sac, SacConfig, SacStats};
pub use train_metrics::{TrainMetrics, TrainSummary};
pub use train_run::{TrainError, TrainRun};
pub use transitions::{TransitionError, Transitions, next_step_features};
pub use untrained_checkpoint::write_untrained_checkpoint;
pub use update_bench::{UpdateBenchError, UpdateBenchReport, bench_updates};
pub use update_bench_args::UpdateBenchArgs;
