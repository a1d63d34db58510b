//! Read access to a mapped store, shared by the read-only and the writable map.

use std::sync::atomic::{AtomicU64, Ordering};

use sacnav_shared::FrameLayout;

use crate::format::{
    HEADER_BYTES, IndexHeader, RECORD_BYTES, RECORD_GEN, UnrollRecord, index_field,
};
use crate::store_counters::StoreCounters;
use crate::store_geometry::StoreGeometry;

/// Read access to a mapped store, for the read-only map and the writer's map alike: loads of
/// the index header's counters and the records' seqlock words, and pointers into records and
/// slots, every index checked against the geometry (in release builds too).
pub(crate) trait StoreRead {
    /// The store's shape.
    fn geometry(&self) -> &StoreGeometry;
    /// The frame layout of its slots.
    fn layout(&self) -> &FrameLayout;
    /// The first byte of the index mapping (`index_bytes` long, page-aligned).
    fn index_base(&self) -> *const u8;
    /// The first byte of shard `i`'s mapping (`i < shard_count`; `shard_bytes` long).
    fn shard_base(&self, i: usize) -> *const u8;

    /// An atomic load of the u64 at byte `offset` of the index header.
    fn header_load(&self, offset: usize, order: Ordering) -> u64 {
        // SAFETY: the index mapping is page-aligned, at least HEADER_BYTES long and outlives
        // `&self`.
        unsafe { index_header_load(self.index_base(), offset, order) }
    }

    /// An atomic load of record `idx`'s seqlock word (`idx < record_capacity`).
    fn record_gen_load(&self, idx: u64, order: Ordering) -> u64 {
        let word = self.record_ptr(idx).cast::<u8>();
        // SAFETY: `record_ptr` checked the index; records are 512-byte aligned in a
        // page-aligned mapping, so the word at RECORD_GEN is 8-aligned. Only `load` is called
        // (sound on read-only memory, as in `header_load`); the writer stores it atomically.
        unsafe { (*word.add(RECORD_GEN).cast::<AtomicU64>()).load(order) }
    }

    /// Pointer to record `idx`; panics unless `idx < record_capacity`.
    fn record_ptr(&self, idx: u64) -> *const UnrollRecord {
        assert!(
            idx < self.geometry().record_capacity,
            "record {idx} out of range"
        );
        // SAFETY: idx < record_capacity, and the mapping holds HEADER_BYTES + capacity records.
        unsafe {
            self.index_base()
                .add(HEADER_BYTES + idx as usize * RECORD_BYTES)
                .cast::<UnrollRecord>()
        }
    }

    /// Pointer to the first byte of global slot `slot`; panics unless `slot < total_slots`.
    fn slot_ptr(&self, slot: u64) -> *const u8 {
        let g = self.geometry();
        assert!(slot < g.total_slots(), "slot {slot} out of range");
        let shard = (slot / g.slots_per_shard) as usize;
        let local = slot % g.slots_per_shard;
        // SAFETY: shard < shard_count and local < slots_per_shard, so the offset lies inside
        // the shard mapping of HEADER_BYTES + slots_per_shard * slot_bytes bytes.
        unsafe {
            self.shard_base(shard)
                .add(HEADER_BYTES + (local * g.slot_bytes) as usize)
        }
    }

    /// A snapshot of the counters in the index header.
    fn counters(&self) -> StoreCounters {
        // SAFETY: as in `header_load`.
        unsafe { index_counters(self.index_base()) }
    }
}

/// An atomic load of the u64 at byte `offset` of the index header at `base`.
///
/// # Safety
/// `base` is the first byte of a mapped store index, page-aligned, at least `HEADER_BYTES`
/// long and mapped for as long as the call runs.
pub(crate) unsafe fn index_header_load(base: *const u8, offset: usize, order: Ordering) -> u64 {
    assert!(offset.is_multiple_of(8) && offset + 8 <= size_of::<IndexHeader>());
    // SAFETY: by the caller's contract the header lies at `base`, page-aligned, and `offset` is
    // 8-aligned inside it. Only `load` is called on this reference: an aligned, lock-free
    // 8-byte atomic load, which is sound on read-only memory (see std::sync::atomic, "Atomic
    // accesses to read-only memory"); every process accesses these words atomically.
    unsafe { (*base.add(offset).cast::<AtomicU64>()).load(order) }
}

/// A snapshot of the counters in the index header at `base`.
///
/// # Safety
/// As for [`index_header_load`].
pub(crate) unsafe fn index_counters(base: *const u8) -> StoreCounters {
    // SAFETY: the caller's contract is `index_header_load`'s.
    let load = |field| unsafe { index_header_load(base, field, Ordering::Relaxed) };
    StoreCounters {
        live_frames: load(index_field::LIVE_FRAMES),
        live_unrolls: load(index_field::LIVE_UNROLLS),
        committed_unrolls: load(index_field::COMMIT_COUNT),
        committed_frames: load(index_field::COMMITTED_FRAMES),
        evicted_unrolls: load(index_field::EVICTED_UNROLLS),
    }
}
