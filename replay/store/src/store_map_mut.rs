//! The writable map of a store, which only the replay (the single writer) opens.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;

use memmap2::MmapMut;
use sacnav_shared::FrameLayout;

use crate::format::{
    HEADER_BYTES, INDEX_FILE, IndexHeader, RECORD_GEN, ShardHeader, UnrollRecord, shard_file,
};
use crate::store_files::{check_shard_header, check_space, map_rw, read_index_header};
use crate::store_geometry::StoreGeometry;
use crate::store_open_error::{StoreOpenError, io_err};
use crate::store_read::StoreRead;

/// The files of a store mapped writable, with raw pointers into the mappings it owns.
pub(crate) struct StoreMapMut {
    geometry: StoreGeometry,
    layout: FrameLayout,
    dir: PathBuf,
    index: *mut u8,
    shards: Vec<*mut u8>,
    _maps: (MmapMut, Vec<MmapMut>),
}

impl std::fmt::Debug for StoreMapMut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoreMapMut")
            .field("dir", &self.dir)
            .field("geometry", &self.geometry)
            .finish()
    }
}

// SAFETY: the pointers point into mappings owned by the same struct; they stay valid until it
// drops, and all shared mutation goes through atomics or the single-writer discipline
// documented on `ShardStore`.
unsafe impl Send for StoreMapMut {}

impl StoreMapMut {
    /// Opens the store of `wanted` in `dir`, creating it (configured as `capacity_mib`, for
    /// the error when it does not fit) when there is none; tells whether it existed.
    pub(crate) fn open(
        dir: &Path,
        wanted: &StoreGeometry,
        capacity_mib: u64,
    ) -> Result<(Self, bool), StoreOpenError> {
        let index_path = dir.join(INDEX_FILE);
        let existed = index_path.exists();
        let mut index_map;
        if existed {
            index_map = map_rw(
                &index_path,
                std::fs::metadata(&index_path)
                    .map_err(io_err(&index_path))?
                    .len(),
                false,
            )?;
            let h = read_index_header(&index_path, &index_map)?;
            let stored = StoreGeometry::from_index_header(&h);
            if let Some(err) = stored.mismatch(wanted, dir) {
                return Err(err);
            }
            if index_map.len() as u64 != wanted.index_bytes() {
                return Err(StoreOpenError::NotAStore {
                    path: index_path,
                    reason: format!(
                        "size {} bytes, expected {}",
                        index_map.len(),
                        wanted.index_bytes()
                    ),
                });
            }
        } else {
            // Write the shards first, the index last: an index file means a complete store.
            let tmp = dir.join(format!("{INDEX_FILE}.tmp"));
            let _ = std::fs::remove_file(&tmp);
            check_space(dir, wanted, capacity_mib)?;
            index_map = map_rw(&tmp, wanted.index_bytes(), true)?;
            let header = wanted.index_header();
            index_map[..size_of::<IndexHeader>()].copy_from_slice(bytemuck::bytes_of(&header));
            for i in 0..wanted.shard_count {
                let path = dir.join(shard_file(i));
                let mut shard = map_rw(&path, wanted.shard_bytes(), true)?;
                let h = wanted.shard_header(i);
                shard[..size_of::<ShardHeader>()].copy_from_slice(bytemuck::bytes_of(&h));
                shard.flush_range(0, HEADER_BYTES).map_err(io_err(&path))?;
                drop(shard);
            }
            index_map.flush().map_err(io_err(&tmp))?;
            std::fs::rename(&tmp, &index_path).map_err(io_err(&index_path))?;
        }
        let index = index_map.as_mut_ptr();
        let mut shards = Vec::new();
        let mut shard_maps = Vec::new();
        for i in 0..wanted.shard_count {
            let path = dir.join(shard_file(i));
            let mut map = map_rw(&path, wanted.shard_bytes(), false)?;
            check_shard_header(&path, &map, wanted, i)?;
            shards.push(map.as_mut_ptr());
            shard_maps.push(map);
        }
        let layout = FrameLayout::new(&wanted.layout).map_err(|e| StoreOpenError::NotAStore {
            path: dir.to_path_buf(),
            reason: format!("layout is invalid: {e}"),
        })?;
        let map = Self {
            geometry: wanted.clone(),
            layout,
            dir: dir.to_path_buf(),
            index,
            shards,
            _maps: (index_map, shard_maps),
        };
        Ok((map, existed))
    }

    /// The atomic u64 at byte `offset` of the index header, to store or update; panics unless
    /// `offset` is an 8-aligned field of the header.
    pub(crate) fn header_atomic(&self, offset: usize) -> &AtomicU64 {
        assert!(offset.is_multiple_of(8) && offset + 8 <= size_of::<IndexHeader>());
        // SAFETY: the writable mapping is page-aligned and outlives `&self`; `offset` is
        // 8-aligned inside the header; every process accesses these fields atomically only.
        unsafe { AtomicU64::from_ptr(self.index.add(offset).cast::<u64>()) }
    }

    /// Record `idx`'s seqlock word, to store; panics unless `idx < record_capacity`.
    pub(crate) fn record_gen(&self, idx: u64) -> &AtomicU64 {
        let record = self.record_ptr_mut(idx).cast::<u8>();
        // SAFETY: records are 512-byte aligned within the page-aligned writable mapping, so
        // the generation word is 8-aligned; every process accesses it atomically.
        unsafe { AtomicU64::from_ptr(record.add(RECORD_GEN).cast::<u64>()) }
    }

    /// Writable pointer to record `idx`; panics unless `idx < record_capacity`.
    pub(crate) fn record_ptr_mut(&self, idx: u64) -> *mut UnrollRecord {
        // The checked offset of the read pointer, into the writable mapping it came from.
        self.record_ptr(idx).cast_mut()
    }

    /// Writable pointer to global slot `slot`; panics unless `slot < total_slots`.
    pub(crate) fn slot_ptr_mut(&self, slot: u64) -> *mut u8 {
        self.slot_ptr(slot).cast_mut()
    }
}

impl StoreRead for StoreMapMut {
    fn geometry(&self) -> &StoreGeometry {
        &self.geometry
    }

    fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    fn index_base(&self) -> *const u8 {
        self.index
    }

    fn shard_base(&self, i: usize) -> *const u8 {
        self.shards[i]
    }
}
