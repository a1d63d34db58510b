//! The sacnav replay store: unrolls of up to `max_unroll` steps appended into pre-allocated,
//! memory-mapped shard files by one writer (the replay process), committed through an index of
//! seqlocked records; readers in other processes verify the store and sample crops of
//! consecutive steps from committed unrolls, without deserialization.
//!
//! The format is documented byte by byte in `replay/store/FORMAT.md`.
//!
//! ```
//! use sacnav_store::{CropSampler, OpenUnroll, ShardStore};
//! use sacnav_shared::{Config, CropBatch, FrameFlags, FrameHeader};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let config = Config::from_toml(
//!     "[layout]\nwidth = 8\nheight = 8\n[replay]\nstorage = \"dir\"\ncapacity_mib = 8\nmax_collectors = 4",
//!     "example",
//! ).unwrap();
//! let (mut store, _recovery) = ShardStore::open(dir.path(), &config).unwrap();
//!
//! // One unroll of 30 steps from collector 1.
//! let mut unroll = OpenUnroll::new(1, 7, 0);
//! let body = vec![0u8; config.layout.body_bytes()];
//! for step in 0..30 {
//!     let mut h = FrameHeader::new(&config.layout);
//!     h.collector_id = 1;
//!     h.episode_id = 7;
//!     h.step = step;
//!     h.flags = if step == 0 { FrameFlags::EPISODE_START } else { 0 };
//!     h.checksum = sacnav_shared::frame_checksum(&h, &body);
//!     store.push_frame(&mut unroll, &h, &body).unwrap();
//! }
//! store.commit(unroll, 0);
//!
//! // A reader (usually another process) samples crops of 20 steps.
//! let mut sampler = CropSampler::open(dir.path(), Some(&config.layout), 42).unwrap();
//! let mut batch = CropBatch::new(&config.layout, 4, 20);
//! sampler.sample(&mut batch).unwrap();
//! assert!(batch.valid.iter().all(|&v| v == 1));
//! assert!(batch.crops.iter().all(|c| c.first_step <= 10));
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod format;
mod sampler;
mod shard_dir;
mod step_mark;
mod store;
mod store_check;
mod store_counter_view;
mod store_counters;
mod store_files;
mod store_geometry;
mod store_map;
mod store_map_mut;
mod store_open_error;
mod store_read;
mod stream_copy;
mod verify;

pub use sampler::{CropSampler, SampleError, SamplerStats};
pub use shard_dir::{
    existing_shard_dir, prepare_shard_dir, remove_orphans, remove_store, writer_is_running,
};
pub use step_mark::StepMark;
pub use store::{OpenUnroll, Recovery, ShardStore, StoreWriteError};
pub use store_check::StoredFrameError;
pub use store_counter_view::StoreCounterView;
pub use store_counters::StoreCounters;
pub use store_geometry::StoreGeometry;
pub use store_open_error::StoreOpenError;
pub use verify::{UnrollSummary, VerifyProblem, VerifyReport, committed_unrolls, verify_run_dir};
