//! The sacnav collector: steps an environment, writes one fixed-layout frame per step straight
//! into a loaned iceoryx2 sample, and publishes it to the replay.
//!
//! Sources: `synthetic` (deterministic frames derived from collector id, episode and step, for
//! measuring and crash-testing the pipeline) and `sim` (the `sacnav-sim` simulator driven by a
//! scripted policy or the learner's newest actor; [`SimBatch`] steps several environments per
//! process and renders their views in one pass). [`collect`] is the whole process.
//!
//! ```
//! use sacnav_collector::FrameSource;
//! use sacnav_shared::{FrameHeader, FrameLayout, LayoutConfig, SyntheticSource, validate_frame};
//!
//! let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
//! let mut source = SyntheticSource::new(&layout, 0, 1, (5, 250));
//! let mut storage = vec![0u64; layout.body_bytes() / 8];
//! let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
//! let mut header = FrameHeader::new(&layout);
//! FrameSource::advance(&mut source).unwrap();
//! FrameSource::write(&mut source, &mut header, body);
//! assert!(validate_frame(&layout, 0, &header, body).is_ok());
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod collect;
mod frame_source;
mod learned_lanes;
mod sample_pace;
mod sim_batch;

pub use collect::{CollectError, CollectOptions, CollectSummary, SourceKind, collect};
pub use frame_source::{FrameSource, PolicyKind, SimSource, SourceError};
pub use learned_lanes::LearnedLanes;
pub use sacnav_sim::episode_seed;
pub use sample_pace::{SamplePace, SamplePaceError};
pub use sim_batch::SimBatch;
