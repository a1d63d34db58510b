//! Pieces every sacnav process agrees on: the fixed frame layout, the run configuration,
//! frame validation, the paths of a run directory ([`RunDir`]), how iceoryx2 services of one
//! run are named and both ends of each ([`FramePublisher`], [`WeightsPublisher`],
//! [`FrameSubscriber`], [`WeightsSubscriber`]), TensorBoard event files ([`EventFile`]), and
//! deterministic synthetic frames for tests and benchmarks.
//!
//! A frame is one environment step: a [`FrameHeader`] (a `#[repr(C)]`, padding-free, `Pod`
//! struct) followed by a body whose per-modality offsets come from a [`FrameLayout`] computed
//! once at start-up.
//!
//! ```
//! use sacnav_shared::{FrameFlags, FrameHeader, FrameLayout, LayoutConfig};
//!
//! let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
//! // Frames live in 8-byte aligned memory (iceoryx2 samples, shard slots).
//! let mut storage = vec![0u64; layout.frame_bytes() / 8];
//! let frame: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
//! let (header, body) = frame.split_at_mut(FrameHeader::SIZE);
//! let header: &mut FrameHeader = bytemuck::from_bytes_mut(header);
//! *header = FrameHeader::new(&layout);
//! header.collector_id = 3;
//! header.flags = FrameFlags::EPISODE_START; // step 0
//! layout.body_mut(body).rgb_mut().unwrap()[0] = 255;
//! header.checksum = sacnav_shared::frame_checksum(&header, &body);
//! assert!(sacnav_shared::validate_frame(&layout, 3, header, body).is_ok());
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod action_bound;
mod bridge_config;
mod checkpoint_dir;
mod checkpoint_intact;
mod checksum;
mod collector_config;
mod config;
mod config_error;
mod config_file;
mod count_file;
mod count_file_error;
mod count_view;
mod crc32c;
mod crop_batch;
mod crop_starts;
mod event_file;
mod event_file_error;
mod event_record;
mod fan_in;
mod fan_in_sink;
mod frame_publisher;
mod frame_subscriber;
mod header;
mod home_config;
mod keep_freed_heap;
mod layout;
mod learner_config;
mod owner_only;
mod process_log;
mod publisher_presence;
mod rate_meter;
mod replay_config;
mod rng;
mod run;
mod run_dir;
mod sample_rate_limit;
mod sampler_config;
mod sim_config;
mod synthetic;
mod unix_time;
mod validate;
mod views;
mod weights_header;
mod weights_publisher;
mod weights_subscriber;
mod write_atomic;

pub use action_bound::ActionBound;
pub use bridge_config::BridgeConfig;
pub use checkpoint_dir::{
    CheckpointDir, CheckpointError, complete_checkpoints, copy_checkpoint, latest_checkpoint,
    remove_incomplete, write_checkpoint,
};
pub use checkpoint_intact::{IntactCheckpoint, newest_intact_checkpoint};
pub use checksum::frame_checksum;
pub use collector_config::CollectorConfig;
pub use config::{Config, MAX_UNROLL_LIMIT, MIN_CROP_LEN};
pub use config_error::ConfigError;
pub use config_file::ConfigFile;
pub use count_file::{COUNT_FILE_MAGIC, CountFile};
pub use count_file_error::CountFileError;
pub use count_view::CountView;
pub use crc32c::{crc32c, masked_crc32c};
pub use crop_batch::{CropBatch, CropInfo};
pub use crop_starts::CropStarts;
pub use event_file::EventFile;
pub use event_file_error::EventFileError;
pub use event_record::{EVENT_FILE_VERSION, EventRecord, intact_records};
pub use fan_in::{BATCH_PER_STREAM, FanIn, FanInError};
pub use fan_in_sink::{Admit, FanInSink, Flow};
pub use frame_publisher::{FramePublisher, FrameSample, PublishError, PublishStats};
pub use frame_subscriber::{FrameReceived, FrameSubscribeError, FrameSubscriber};
pub use header::{FrameFlags, FrameHeader, GOAL_CLASSES, NUM_GOAL_CLASSES};
pub use home_config::{HomeConfig, ROOM_TYPE_NAMES};
pub use keep_freed_heap::{MMAP_THRESHOLD, TRIM_THRESHOLD, keep_freed_heap};
pub use layout::{FrameLayout, LIDAR_RAYS, LayoutConfig, LayoutError, Modality};
pub use learner_config::{LearnerConfig, MAX_ACT_WINDOW, NetPreset};
pub use owner_only::owner_only;
pub use process_log::{DEFAULT_LOG_FILTER, LOG_FORMAT_ENV, LogFormat, LogInitError, ProcessLog};
pub use publisher_presence::PublisherPresence;
pub use rate_meter::RateMeter;
pub use replay_config::{ReplayConfig, StorageKind};
pub use rng::{SplitMix64, mix64};
pub use run::{FrameService, RunIpc, RunIpcError, WakeService, WeightsService};
pub use run_dir::RunDir;
pub use sample_rate_limit::SampleRateLimit;
pub use sampler_config::SamplerConfig;
pub use sim_config::{CollisionMode, SimConfig};
pub use synthetic::{SyntheticFrames, SyntheticSource, episode_len};
pub use unix_time::now_unix_s;
pub use validate::{FrameError, validate_frame};
pub use views::{BodyMut, BodyRef};
pub use weights_header::WeightsHeader;
pub use weights_publisher::{WeightsPublishError, WeightsPublisher};
pub use weights_subscriber::{WeightsSubscribeError, WeightsSubscriber};
pub use write_atomic::write_atomic;
