//! The crop sampler: reads a store from another process and copies uniform random crops of
//! consecutive steps straight into caller-provided batch buffers.

use std::path::Path;
use std::sync::atomic::{Ordering, fence};

use sacnav_shared::{
    CropBatch, CropInfo, CropStarts, FrameHeader, FrameLayout, Modality, SplitMix64,
};

use crate::format::{UnrollRecord, index_field, is_live};
use crate::shard_dir::existing_shard_dir;
use crate::store_counters::StoreCounters;
use crate::store_map::StoreMap;
use crate::store_open_error::StoreOpenError;
use crate::store_read::StoreRead;

/// Picks (record, offset) pairs that fail before a crop is given up as unobtainable.
const MAX_ATTEMPTS: u64 = 1_000_000;

/// Why a batch could not be sampled.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// No unroll is committed yet.
    #[error("the store holds no committed unroll yet")]
    Empty,
    /// The batch was shaped for another layout.
    #[error("batch buffers were made for layout hash {batch:016x}, the store has {store:016x}")]
    Layout {
        /// Batch layout hash.
        batch: u64,
        /// Store layout hash.
        store: u64,
    },
    /// Too many attempts failed (the writer evicts faster than crops can be read).
    #[error("no crop could be read in {0} attempts")]
    Starved(u64),
}

/// Counters of a sampler's work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SamplerStats {
    /// Crops delivered.
    pub crops: u64,
    /// Picks of a record that was not live.
    pub misses: u64,
    /// Picks rejected to keep positions uniform.
    pub rejections: u64,
    /// Crops whose unroll was overwritten during the copy, then retried.
    pub torn: u64,
}

/// Samples crops of `T` steps uniformly over every valid crop position of the committed
/// unrolls: each unroll of length `L ≥ T` has `L − T + 1` positions, a shorter one has one
/// (padded, with a validity mask); with [`CropStarts::EveryStep`] (see
/// [`CropSampler::with_starts`]) every step is a position and a crop that reaches past the
/// unroll's end is padded. Crops never cross an unroll boundary.
///
/// A pick draws a sequence number uniformly from the live window of the index and accepts it
/// with probability `positions / max_positions` (rejection sampling), so the cost per crop does
/// not depend on the store size. Each copy is guarded by the record's seqlock: a crop whose
/// unroll was evicted mid-copy is detected and retried.
#[derive(Debug)]
pub struct CropSampler {
    map: StoreMap,
    rng: SplitMix64,
    stats: SamplerStats,
    starts: CropStarts,
    burn_in: u32,
}

impl CropSampler {
    /// Maps the store of run directory `run_dir` read-only.
    ///
    /// With `expected`, refuses a store of another frame layout, naming both.
    pub fn open(
        run_dir: &Path,
        expected: Option<&FrameLayout>,
        seed: u64,
    ) -> Result<Self, StoreOpenError> {
        let dir = existing_shard_dir(run_dir)?;
        Self::open_dir(&dir, expected, seed)
    }

    /// Maps the store in shard directory `dir` read-only.
    pub fn open_dir(
        dir: &Path,
        expected: Option<&FrameLayout>,
        seed: u64,
    ) -> Result<Self, StoreOpenError> {
        let map = StoreMap::open(dir)?;
        if let Some(layout) = expected
            && layout.hash() != map.layout().hash()
        {
            return Err(StoreOpenError::Mismatch {
                dir: dir.to_path_buf(),
                field: "layout",
                stored: map.layout().to_string(),
                configured: layout.to_string(),
            });
        }
        Ok(Self {
            map,
            rng: SplitMix64::new(seed),
            stats: SamplerStats::default(),
            starts: CropStarts::Inside,
            burn_in: 0,
        })
    }

    /// Crops start where `starts` allows (`sampler.crop_starts`; [`CropStarts::Inside`]
    /// unless set), and with [`CropStarts::EveryStep`] at least `burn_in` steps before their
    /// unroll's end, so that each crop has a step past its burn-in.
    pub fn with_starts(mut self, starts: CropStarts, burn_in: u32) -> Self {
        self.starts = starts;
        self.burn_in = burn_in;
        self
    }

    /// The store's frame layout.
    pub fn layout(&self) -> &FrameLayout {
        self.map.layout()
    }

    /// The store's counters right now.
    pub fn counters(&self) -> StoreCounters {
        self.map.counters()
    }

    /// Work counters so far.
    pub fn stats(&self) -> SamplerStats {
        self.stats
    }

    /// Fills every crop of `batch`.
    pub fn sample(&mut self, batch: &mut CropBatch) -> Result<(), SampleError> {
        if batch.layout_hash() != self.map.layout().hash() {
            return Err(SampleError::Layout {
                batch: batch.layout_hash(),
                store: self.map.layout().hash(),
            });
        }
        for b in 0..batch.batch() {
            self.sample_one(batch, b)?;
        }
        Ok(())
    }

    /// Copies committed unroll `seq` (up to `batch.crop_len()` of its steps, the rest padded)
    /// into crop 0 of `batch`, guarded by the record's seqlock as [`CropSampler::sample`] is.
    /// `None` when no live unroll has that sequence number (not committed yet, or evicted).
    /// With [`crate::committed_unrolls`], this reads a collector's stream back in order.
    pub fn read_unroll(
        &self,
        seq: u64,
        batch: &mut CropBatch,
    ) -> Result<Option<CropInfo>, SampleError> {
        if batch.layout_hash() != self.map.layout().hash() {
            return Err(SampleError::Layout {
                batch: batch.layout_hash(),
                store: self.map.layout().hash(),
            });
        }
        let capacity = self.map.geometry().record_capacity;
        let max_unroll = self.map.geometry().max_unroll;
        let idx = seq % capacity;
        for _ in 0..MAX_ATTEMPTS {
            let generation = self.map.record_gen_load(idx, Ordering::Acquire);
            if !is_live(generation) {
                return Ok(None);
            }
            // SAFETY: idx < capacity; a race with the writer is caught by the re-check below.
            let record: UnrollRecord = unsafe { std::ptr::read_volatile(self.map.record_ptr(idx)) };
            if record.seq != seq {
                return Ok(None);
            }
            let len = record.len.min(max_unroll);
            let valid = len.min(batch.crop_len() as u32);
            if !self.copy_crop(batch, 0, &record.slots[..valid as usize]) {
                continue;
            }
            fence(Ordering::Acquire);
            if self.map.record_gen_load(idx, Ordering::Relaxed) != generation {
                continue;
            }
            return Ok(Some(CropInfo {
                seq,
                collector_id: record.collector_id,
                episode_id: record.episode_id,
                first_step: record.first_step,
                len: valid,
                unroll_flags: record.flags,
                ends_unroll: valid == len,
            }));
        }
        Err(SampleError::Starved(MAX_ATTEMPTS))
    }

    fn sample_one(&mut self, batch: &mut CropBatch, b: usize) -> Result<(), SampleError> {
        let t_len = batch.crop_len() as u32;
        let max_unroll = self.map.geometry().max_unroll;
        let (starts, burn_in) = (self.starts, self.burn_in);
        let positions = move |len| starts.positions(len, t_len, burn_in);
        let max_positions = u64::from(positions(max_unroll));
        let capacity = self.map.geometry().record_capacity;
        for _ in 0..MAX_ATTEMPTS {
            let lo = self
                .map
                .header_load(index_field::LIVE_LO, Ordering::Acquire);
            let hi = self
                .map
                .header_load(index_field::COMMIT_COUNT, Ordering::Acquire);
            if hi <= lo {
                return Err(SampleError::Empty);
            }
            let seq = lo + self.rng.below(hi - lo);
            let idx = seq % capacity;
            let generation = self.map.record_gen_load(idx, Ordering::Acquire);
            if !is_live(generation) {
                self.stats.misses += 1;
                continue;
            }
            // SAFETY: idx < capacity; the copy may race with the writer, which the generation
            // re-check detects before anything read here is trusted.
            let record: UnrollRecord = unsafe { std::ptr::read_volatile(self.map.record_ptr(idx)) };
            let len = record.len.min(max_unroll);
            if record.seq != seq || len == 0 {
                self.stats.misses += 1;
                continue;
            }
            let w = positions(len);
            if self.rng.below(max_positions) >= u64::from(w) {
                self.stats.rejections += 1;
                continue;
            }
            let offset = self.rng.below(u64::from(w)) as u32;
            let valid = (len - offset).min(t_len);
            if !self.copy_crop(
                batch,
                b,
                &record.slots[offset as usize..(offset + valid) as usize],
            ) {
                self.stats.torn += 1;
                continue;
            }
            fence(Ordering::Acquire);
            if self.map.record_gen_load(idx, Ordering::Relaxed) != generation {
                self.stats.torn += 1;
                continue;
            }
            batch.crops[b] = CropInfo {
                seq,
                collector_id: record.collector_id,
                episode_id: record.episode_id,
                first_step: record.first_step + offset,
                len: valid,
                unroll_flags: record.flags,
                ends_unroll: offset + valid == len,
            };
            self.stats.crops += 1;
            return Ok(());
        }
        Err(SampleError::Starved(MAX_ATTEMPTS))
    }

    /// Copies the frames of `slots` into crop `b` and pads the rest. False if a slot id is out of
    /// range (a record torn by a concurrent rewrite).
    fn copy_crop(&self, batch: &mut CropBatch, b: usize, slots: &[u32]) -> bool {
        let total = self.map.geometry().total_slots();
        if slots.iter().any(|&s| u64::from(s) >= total) {
            return false;
        }
        let layout = self.map.layout();
        let t_len = batch.crop_len();
        let ranges = Modality::ALL.map(|m| layout.range(m));
        for t in 0..t_len {
            let i = b * t_len + t;
            let dsts: [&mut [u8]; 5] = [
                &mut batch.rgb,
                bytemuck::cast_slice_mut(&mut batch.depth),
                &mut batch.mask,
                bytemuck::cast_slice_mut(&mut batch.lidar),
                bytemuck::cast_slice_mut(&mut batch.state),
            ];
            if let Some(&slot) = slots.get(t) {
                let src = self.map.slot_ptr(u64::from(slot));
                // SAFETY: slot < total_slots, so src..src + slot_bytes is mapped; each range
                // lies inside the body; destinations are exactly one step long. Concurrent
                // rewrites are detected by the caller's seqlock re-check.
                unsafe {
                    std::ptr::copy_nonoverlapping(
                        src,
                        (&mut batch.headers[i] as *mut FrameHeader).cast::<u8>(),
                        FrameHeader::SIZE,
                    );
                    for (dst, range) in dsts.into_iter().zip(&ranges) {
                        if let Some(r) = range {
                            let n = r.len();
                            let d = &mut dst[i * n..(i + 1) * n];
                            std::ptr::copy_nonoverlapping(
                                src.add(FrameHeader::SIZE + r.start),
                                d.as_mut_ptr(),
                                n,
                            );
                        }
                    }
                }
                batch.valid[i] = 1;
            } else {
                batch.headers[i] = bytemuck::Zeroable::zeroed();
                for (dst, range) in dsts.into_iter().zip(&ranges) {
                    if let Some(r) = range {
                        let n = r.len();
                        dst[i * n..(i + 1) * n].fill(0);
                    }
                }
                batch.valid[i] = 0;
            }
        }
        true
    }
}
