//! The single writer of a replay store: slot allocation, eviction, commits, crash recovery.

use std::fs::File;
use std::path::Path;
use std::sync::atomic::{Ordering, fence};

use sacnav_shared::{Config, FrameHeader, FrameLayout};

use crate::format::{RECORD_SLOTS, UnrollFlags, UnrollRecord, index_field, is_live};
use crate::shard_dir::prepare_shard_dir;
use crate::step_mark::StepMark;
use crate::store_check::{RecordCheck, check_record};
use crate::store_counters::StoreCounters;
use crate::store_geometry::StoreGeometry;
use crate::store_map_mut::StoreMapMut;
use crate::store_open_error::StoreOpenError;
use crate::store_read::StoreRead;
use crate::stream_copy::{copy_streaming, store_fence};

/// Owner of a free slot.
const FREE: u32 = u32::MAX;
/// Owner of a slot held by an open (uncommitted) unroll.
const OPEN: u32 = u32::MAX - 1;

/// Why a frame could not be stored.
#[derive(Debug, thiserror::Error)]
pub enum StoreWriteError {
    /// Every slot is held by an open unroll.
    #[error("every one of the {0} slots is held by an open unroll; raise replay.capacity_mib")]
    Full(u64),
    /// The unroll already holds `max_unroll` frames.
    #[error("unroll already holds {0} frames")]
    UnrollFull(u32),
}

/// What recovery found in an existing store.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// Whether the store existed before.
    pub existed: bool,
    /// Committed unrolls found intact.
    pub unrolls: u64,
    /// Frames in them.
    pub frames: u64,
    /// Records dropped: half-written, or with a frame that fails its checks.
    pub discarded: u64,
    /// Each collector's last step among the unrolls kept: where its stream stands in the
    /// store (a frame at or before it was stored already).
    pub last_steps: std::collections::BTreeMap<u32, StepMark>,
}

/// An unroll being assembled: frames already sit in their final slots, invisible to readers
/// until [`ShardStore::commit`].
#[derive(Debug, Clone)]
pub struct OpenUnroll {
    /// Collector id.
    pub collector_id: u32,
    /// Episode id.
    pub episode_id: u64,
    /// Step of the first frame.
    pub first_step: u32,
    /// Slots of the frames, in order.
    pub slots: Vec<u32>,
}

impl OpenUnroll {
    /// An empty unroll starting at `first_step` of the episode.
    pub fn new(collector_id: u32, episode_id: u64, first_step: u32) -> Self {
        Self {
            collector_id,
            episode_id,
            first_step,
            slots: Vec::with_capacity(RECORD_SLOTS),
        }
    }

    /// Frames so far.
    pub fn len(&self) -> u32 {
        self.slots.len() as u32
    }

    /// Whether it holds no frame.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Step index the next frame must have.
    pub fn next_step(&self) -> u32 {
        self.first_step + self.len()
    }
}

/// The writer side of a store: pre-allocated, memory-mapped shard files plus an index of
/// committed unrolls.
///
/// Frames are written straight into their slot; an unroll becomes visible when its index record
/// is published (seqlock generation made even, with release ordering). When no slot is free the
/// allocation cursor evicts the unroll that owns the next slot: the ring order makes that the
/// oldest. One writer per store, enforced with an `flock` on `writer.lock`.
#[derive(Debug)]
pub struct ShardStore {
    map: StoreMapMut,
    layout: FrameLayout,
    owner: Vec<u32>,
    total_slots: u64,
    record_capacity: u64,
    _lock: File,
}

impl ShardStore {
    /// Opens (creating or recovering) the store of `run_dir` as configured.
    pub fn open(run_dir: &Path, config: &Config) -> Result<(Self, Recovery), StoreOpenError> {
        let dir = prepare_shard_dir(run_dir, config.replay.storage)?;
        Self::open_dir(&dir, config)
    }

    /// Opens (creating or recovering) the store in shard directory `dir`.
    pub fn open_dir(dir: &Path, config: &Config) -> Result<(Self, Recovery), StoreOpenError> {
        let lock = lock_writer(dir)?;
        let geometry = StoreGeometry::from_config(config);
        let (map, existed) = StoreMapMut::open(dir, &geometry, config.replay.capacity_mib)?;
        let total_slots = geometry.total_slots();
        let mut store = Self {
            map,
            layout: config.layout.clone(),
            owner: vec![FREE; total_slots as usize],
            total_slots,
            record_capacity: geometry.record_capacity,
            _lock: lock,
        };
        let recovery = store.recover(existed);
        Ok((store, recovery))
    }

    /// Rebuilds slot ownership from the index, dropping every record that is not intact.
    fn recover(&mut self, existed: bool) -> Recovery {
        let mut rec = Recovery {
            existed,
            ..Default::default()
        };
        let commit_count = self
            .map
            .header_atomic(index_field::COMMIT_COUNT)
            .load(Ordering::Acquire);
        let mut lowest = commit_count;
        let mut frames = 0;
        for idx in 0..self.record_capacity {
            let generation = self.map.record_gen_load(idx, Ordering::Acquire);
            if generation == 0 {
                continue;
            }
            let check = check_record(&self.map, &self.layout, idx);
            let intact = match &check {
                RecordCheck::Live {
                    record,
                    bad_frames: 0,
                    ..
                } => {
                    record.seq < commit_count
                        && record.seq % self.record_capacity == idx
                        && record.slots[..record.len as usize]
                            .iter()
                            .all(|&s| self.owner[s as usize] == FREE)
                }
                _ => false,
            };
            match check {
                RecordCheck::Live { record, .. } if intact => {
                    for &s in &record.slots[..record.len as usize] {
                        self.owner[s as usize] = idx as u32;
                    }
                    let last = StepMark {
                        episode: record.episode_id,
                        step: record.first_step + record.len - 1,
                        ended: record.flags & UnrollFlags::EPISODE_END != 0,
                    };
                    rec.last_steps
                        .entry(record.collector_id)
                        .and_modify(|m| *m = m.max(last))
                        .or_insert(last);
                    rec.unrolls += 1;
                    frames += u64::from(record.len);
                    lowest = lowest.min(record.seq);
                }
                RecordCheck::Dead => {}
                _ => {
                    if is_live(generation) {
                        self.map
                            .record_gen(idx)
                            .store(generation + 1, Ordering::Release);
                    }
                    rec.discarded += 1;
                }
            }
        }
        rec.frames = frames;
        let cursor = self.map.header_atomic(index_field::WRITE_CURSOR);
        if cursor.load(Ordering::Relaxed) >= self.total_slots {
            cursor.store(0, Ordering::Relaxed);
        }
        self.map
            .header_atomic(index_field::LIVE_LO)
            .store(lowest, Ordering::Release);
        self.map
            .header_atomic(index_field::LIVE_FRAMES)
            .store(frames, Ordering::Relaxed);
        self.map
            .header_atomic(index_field::LIVE_UNROLLS)
            .store(rec.unrolls, Ordering::Relaxed);
        // Every committed unroll not kept is gone, as if evicted: commit count = evicted + live.
        self.map
            .header_atomic(index_field::EVICTED_UNROLLS)
            .store(commit_count.saturating_sub(rec.unrolls), Ordering::Relaxed);
        rec
    }

    /// The frame layout of this store.
    pub fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    /// Slots over all shards.
    pub fn total_slots(&self) -> u64 {
        self.total_slots
    }

    /// The store's counters.
    pub fn counters(&self) -> StoreCounters {
        self.map.counters()
    }

    /// Takes the next slot for a frame of an open unroll, evicting the unroll that owns it if
    /// needed. Slots of open unrolls are skipped.
    pub fn alloc_slot(&mut self) -> Result<u32, StoreWriteError> {
        let mut c = self
            .map
            .header_atomic(index_field::WRITE_CURSOR)
            .load(Ordering::Relaxed);
        for _ in 0..self.total_slots {
            let slot = c;
            c = if c + 1 == self.total_slots { 0 } else { c + 1 };
            match self.owner[slot as usize] {
                OPEN => continue,
                FREE => {}
                record => self.evict(u64::from(record)),
            }
            self.owner[slot as usize] = OPEN;
            self.map
                .header_atomic(index_field::WRITE_CURSOR)
                .store(c, Ordering::Relaxed);
            return Ok(slot as u32);
        }
        Err(StoreWriteError::Full(self.total_slots))
    }

    /// Writes a frame into `unroll`'s next slot.
    pub fn push_frame(
        &mut self,
        unroll: &mut OpenUnroll,
        header: &FrameHeader,
        body: &[u8],
    ) -> Result<(), StoreWriteError> {
        debug_assert_eq!(body.len(), self.layout.body_bytes());
        if unroll.slots.len() >= RECORD_SLOTS {
            return Err(StoreWriteError::UnrollFull(unroll.len()));
        }
        let slot = self.alloc_slot()?;
        let dst = self.map.slot_ptr_mut(u64::from(slot));
        // The eviction that freed the slot (a seqlock store) must be visible before any
        // streaming store into it.
        store_fence();
        // SAFETY: `dst` points at a slot of frame_bytes = 128 + body.len() bytes in a writable
        // mapping; the slot is owned by this open unroll (no reader trusts it before commit, and
        // any earlier owner was evicted first), and the sources are disjoint from the store.
        unsafe {
            copy_streaming(dst, bytemuck::bytes_of(header).as_ptr(), FrameHeader::SIZE);
            copy_streaming(dst.add(FrameHeader::SIZE), body.as_ptr(), body.len());
        }
        unroll.slots.push(slot);
        Ok(())
    }

    /// Publishes `unroll` to readers; returns its sequence number. An empty unroll is dropped.
    pub fn commit(&mut self, unroll: OpenUnroll, flags: u32) -> Option<u64> {
        if unroll.is_empty() {
            return None;
        }
        // Every streaming store of the unroll's frames lands before the record is published.
        store_fence();
        let seq = self
            .map
            .header_atomic(index_field::COMMIT_COUNT)
            .load(Ordering::Relaxed);
        let idx = seq % self.record_capacity;
        let generation = self.map.record_gen_load(idx, Ordering::Relaxed);
        if is_live(generation) {
            self.evict(idx);
        }
        let generation = self.map.record_gen_load(idx, Ordering::Relaxed);
        let writing = if generation == 0 { 1 } else { generation };
        self.map.record_gen(idx).store(writing, Ordering::Relaxed);
        fence(Ordering::Release);
        let mut record = UnrollRecord {
            generation: writing,
            seq,
            episode_id: unroll.episode_id,
            collector_id: unroll.collector_id,
            len: unroll.len(),
            first_step: unroll.first_step,
            flags,
            slots: [u32::MAX; RECORD_SLOTS],
            reserved: 0,
        };
        record.slots[..unroll.slots.len()].copy_from_slice(&unroll.slots);
        let ptr = self.map.record_ptr_mut(idx).cast::<u8>();
        let bytes = bytemuck::bytes_of(&record);
        // SAFETY: the record lies in the writable index mapping; its generation word (the first
        // 8 bytes) is odd, so readers ignore the rest while it is rewritten; we skip the word
        // itself so it is only ever written atomically.
        unsafe {
            std::ptr::copy_nonoverlapping(bytes.as_ptr().add(8), ptr.add(8), bytes.len() - 8)
        };
        for &s in &unroll.slots {
            self.owner[s as usize] = idx as u32;
        }
        self.map
            .record_gen(idx)
            .store(writing + 1, Ordering::Release);
        self.map
            .header_atomic(index_field::COMMIT_COUNT)
            .store(seq + 1, Ordering::Release);
        let add = |field: usize, n: u64| {
            self.map
                .header_atomic(field)
                .fetch_add(n, Ordering::Relaxed);
        };
        add(index_field::LIVE_FRAMES, u64::from(unroll.len()));
        add(index_field::LIVE_UNROLLS, 1);
        add(index_field::COMMITTED_FRAMES, u64::from(unroll.len()));
        Some(seq)
    }

    /// Returns an open unroll's slots to the free pool without publishing it.
    pub fn discard(&mut self, unroll: OpenUnroll) {
        for s in unroll.slots {
            self.owner[s as usize] = FREE;
        }
    }

    /// Unpublishes record `idx` and frees its slots.
    fn evict(&mut self, idx: u64) {
        let gen_atomic = self.map.record_gen(idx);
        let generation = gen_atomic.load(Ordering::Relaxed);
        debug_assert!(is_live(generation));
        gen_atomic.store(generation + 1, Ordering::Relaxed);
        // Readers that copy after this point see the odd generation when they re-check.
        fence(Ordering::Release);
        // SAFETY: idx < record_capacity; only this writer mutates records.
        let record = unsafe { std::ptr::read(self.map.record_ptr(idx)) };
        let len = (record.len as usize).min(RECORD_SLOTS);
        for &s in &record.slots[..len] {
            if (s as u64) < self.total_slots && self.owner[s as usize] == idx as u32 {
                self.owner[s as usize] = FREE;
            }
        }
        let sub = |field: usize, n: u64| {
            self.map
                .header_atomic(field)
                .fetch_sub(n, Ordering::Relaxed);
        };
        sub(index_field::LIVE_FRAMES, len as u64);
        sub(index_field::LIVE_UNROLLS, 1);
        self.map
            .header_atomic(index_field::EVICTED_UNROLLS)
            .fetch_add(1, Ordering::Relaxed);
        // Advance the lowest possibly-live sequence number past dead records.
        let lo = self.map.header_atomic(index_field::LIVE_LO);
        let hi = self
            .map
            .header_atomic(index_field::COMMIT_COUNT)
            .load(Ordering::Relaxed);
        let mut l = lo.load(Ordering::Relaxed);
        while l < hi {
            let i = l % self.record_capacity;
            let g = self.map.record_gen_load(i, Ordering::Relaxed);
            // SAFETY: as above.
            let seq = unsafe { (*self.map.record_ptr(i)).seq };
            if is_live(g) && seq == l {
                break;
            }
            l += 1;
        }
        lo.store(l, Ordering::Release);
    }
}

fn lock_writer(dir: &Path) -> Result<File, StoreOpenError> {
    let path = dir.join(crate::format::WRITER_LOCK_FILE);
    let file =
        crate::shard_dir::private_file(&path, false).map_err(|source| StoreOpenError::Io {
            path: path.clone(),
            source,
        })?;
    // The lock is released when the file closes, including when the process is killed.
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(StoreOpenError::Io {
            path,
            source: std::io::Error::other("another replay is writing this store"),
        }),
        Err(std::fs::TryLockError::Error(source)) => Err(StoreOpenError::Io { path, source }),
    }
}
