//! The sacnav collector: steps an environment, writes one fixed-layout frame per step straight
//! into a loaned iceoryx2 sample, and publishes it to the replay.
//!
//! Sources: `synthetic` (deterministic frames derived from collector id, episode and step, for
//! measuring and crash-testing the pipeline) and `sim` (the simulator with a scripted policy,
//! its camera rendered by [`render::Renderer`]; [`SimBatch`] steps several environments per
//! process and renders their views in one pass).
//!
//! ```
//! use sacnav_collector::SyntheticSource;
//! use sacnav_shared::{FrameHeader, FrameLayout, LayoutConfig, validate_frame};
//!
//! let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
//! let mut source = SyntheticSource::new(&layout, 0, 1, (5, 250));
//! let mut storage = vec![0u64; layout.body_bytes() / 8];
//! let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
//! let mut header = FrameHeader::new(&layout);
//! source.advance();
//! source.write(&mut header, body);
//! assert!(validate_frame(&layout, 0, &header, body).is_ok());
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod eval;
mod frame_policy;
mod frame_publisher;
mod frame_source;
pub mod home;
pub mod render;
pub mod sim;
mod sim_batch;
mod synthetic;
mod weights_subscriber;

pub use frame_policy::{FramePolicy, FramePolicyError};
pub use frame_publisher::FrameSample;
pub use frame_publisher::{FramePublisher, PublishError, PublishStats};
pub use frame_source::{FrameSource, PolicyKind, SimSource, SourceError, episode_seed};
pub use sim_batch::SimBatch;
pub use synthetic::{SyntheticFrames, SyntheticSource, episode_len};
pub use weights_subscriber::{WeightsSubscribeError, WeightsSubscriber};
