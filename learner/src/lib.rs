//! The sacnav learner. It trains Soft Actor-Critic on crops of consecutive steps sampled from
//! the replay's shards, which it maps read-only; the networks and the training loop are not
//! part of this crate yet. What it has is the feeding side: the crop sampler and the batch
//! buffers it fills, one contiguous buffer per modality of shape `B × T × …`.
//!
//! ```no_run
//! use sacnav_learner::{CropBatch, CropSampler};
//! use sacnav_shared::Config;
//!
//! let config = Config::load(None).unwrap();
//! let mut sampler = CropSampler::open("runs/latest".as_ref(), Some(&config.layout), 0).unwrap();
//! let mut batch = CropBatch::new(&config.layout, config.sampler.batch as usize, config.sampler.crop_len as usize);
//! sampler.sample(&mut batch).unwrap();
//! // batch.rgb is B × T × H × W × 3 bytes, batch.valid marks padded steps.
//! ```

pub use sacnav_replay::{CropBatch, CropInfo, CropSampler, SampleError, SamplerStats};
