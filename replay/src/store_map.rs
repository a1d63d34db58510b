//! Mapping the files of a replay store: creation, header checks, raw access.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use memmap2::{Mmap, MmapMut, MmapOptions};
use sacnav_shared::{Config, FrameLayout, LayoutConfig, StorageKind};

use crate::format::{
    FORMAT_VERSION, HEADER_BYTES, INDEX_FILE, INDEX_MAGIC, IndexHeader, LAYOUT_DESC_BYTES,
    RECORD_BYTES, RECORD_GEN, SHARD_MAGIC, ShardHeader, UnrollRecord, index_field, shard_file,
};

/// Why a store could not be opened or created.
#[derive(Debug, thiserror::Error)]
pub enum StoreOpenError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Space for the shards could not be reserved.
    #[error(
        "{path}: cannot reserve {bytes} bytes ({source}); free space or lower replay.capacity_mib"
    )]
    NoSpace {
        /// The file.
        path: PathBuf,
        /// Bytes requested.
        bytes: u64,
        /// Why.
        source: std::io::Error,
    },
    /// A file is not a store file of this format.
    #[error("{path} is not a sacnav store file: {reason}")]
    NotAStore {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The store was written with other settings.
    #[error(
        "store in {dir} has {field} = {stored}, the configuration asks for {configured}; use another run directory or remove this one"
    )]
    Mismatch {
        /// The store directory.
        dir: PathBuf,
        /// Which setting.
        field: &'static str,
        /// What the store has.
        stored: String,
        /// What the configuration has.
        configured: String,
    },
    /// No store exists in the run directory.
    #[error("no replay store in {0} (expected {0}/shards/{INDEX_FILE}); has a replay run there?")]
    Missing(PathBuf),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StoreOpenError + '_ {
    move |source| StoreOpenError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The fixed shape of a store, derived from the configuration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoreGeometry {
    /// Frame layout settings.
    pub layout: LayoutConfig,
    /// Frame layout hash.
    pub layout_hash: u64,
    /// Frame layout version.
    pub layout_version: u16,
    /// Frame layout description.
    pub layout_desc: String,
    /// Bytes per slot (= frame bytes).
    pub slot_bytes: u64,
    /// Slots per shard.
    pub slots_per_shard: u64,
    /// Shard files.
    pub shard_count: u32,
    /// Longest unroll.
    pub max_unroll: u32,
    /// Records in the index.
    pub record_capacity: u64,
}

impl StoreGeometry {
    /// The geometry the configuration asks for.
    pub fn from_config(config: &Config) -> Self {
        let total = config.replay.total_slots();
        Self {
            layout: config.layout.config().clone(),
            layout_hash: config.layout.hash(),
            layout_version: FrameLayout::VERSION,
            layout_desc: config.layout.describe(),
            slot_bytes: config.layout.frame_bytes() as u64,
            slots_per_shard: config.replay.slots_per_shard,
            shard_count: config.replay.shard_count,
            max_unroll: config.replay.max_unroll,
            record_capacity: total,
        }
    }

    /// Slots over all shards.
    pub fn total_slots(&self) -> u64 {
        self.slots_per_shard * u64::from(self.shard_count)
    }

    fn index_bytes(&self) -> u64 {
        HEADER_BYTES as u64 + self.record_capacity * RECORD_BYTES as u64
    }

    fn shard_bytes(&self) -> u64 {
        HEADER_BYTES as u64 + self.slots_per_shard * self.slot_bytes
    }

    fn from_index_header(h: &IndexHeader) -> Self {
        let bit = |i: u32| h.layout_modalities & (1 << i) != 0;
        Self {
            layout: LayoutConfig {
                width: h.layout_width,
                height: h.layout_height,
                rgb: bit(0),
                depth: bit(1),
                mask: bit(2),
                lidar: bit(3),
                state: h.layout_state,
            },
            layout_hash: h.layout_hash,
            layout_version: h.layout_version as u16,
            layout_desc: h.layout_desc(),
            slot_bytes: h.slot_bytes,
            slots_per_shard: h.slots_per_shard,
            shard_count: h.shard_count,
            max_unroll: h.max_unroll,
            record_capacity: h.record_capacity,
        }
    }

    fn index_header(&self) -> IndexHeader {
        let mut h: IndexHeader = bytemuck::Zeroable::zeroed();
        h.magic = INDEX_MAGIC;
        h.format_version = FORMAT_VERSION;
        h.max_unroll = self.max_unroll;
        h.layout_hash = self.layout_hash;
        h.layout_version = u32::from(self.layout_version);
        let l = &self.layout;
        h.layout_width = l.width;
        h.layout_height = l.height;
        h.layout_modalities = u32::from(l.rgb)
            | u32::from(l.depth) << 1
            | u32::from(l.mask) << 2
            | u32::from(l.lidar) << 3;
        h.layout_state = l.state;
        h.slot_bytes = self.slot_bytes;
        h.slots_per_shard = self.slots_per_shard;
        h.shard_count = self.shard_count;
        h.record_bytes = RECORD_BYTES as u32;
        h.record_capacity = self.record_capacity;
        let desc = self.layout_desc.as_bytes();
        let n = desc.len().min(LAYOUT_DESC_BYTES);
        h.layout_desc[..n].copy_from_slice(&desc[..n]);
        h.layout_desc_len = n as u32;
        h
    }

    fn shard_header(&self, shard_index: u32) -> ShardHeader {
        let mut h: ShardHeader = bytemuck::Zeroable::zeroed();
        h.magic = SHARD_MAGIC;
        h.format_version = FORMAT_VERSION;
        h.shard_index = shard_index;
        h.shard_count = self.shard_count;
        h.layout_hash = self.layout_hash;
        h.slot_bytes = self.slot_bytes;
        h.slots_per_shard = self.slots_per_shard;
        h
    }

    /// The first setting that differs between `self` (stored) and `wanted` (configured).
    fn mismatch(&self, wanted: &Self, dir: &Path) -> Option<StoreOpenError> {
        let field = |field, stored: String, configured: String| StoreOpenError::Mismatch {
            dir: dir.to_path_buf(),
            field,
            stored,
            configured,
        };
        if self.layout_hash != wanted.layout_hash || self.layout_version != wanted.layout_version {
            return Some(field(
                "layout",
                format!("{} (hash {:016x})", self.layout_desc, self.layout_hash),
                format!("{} (hash {:016x})", wanted.layout_desc, wanted.layout_hash),
            ));
        }
        let pairs = [
            (
                "replay.shard_count",
                u64::from(self.shard_count),
                u64::from(wanted.shard_count),
            ),
            (
                "slots per shard (replay.capacity_mib)",
                self.slots_per_shard,
                wanted.slots_per_shard,
            ),
            (
                "replay.max_unroll",
                u64::from(self.max_unroll),
                u64::from(wanted.max_unroll),
            ),
            ("slot bytes", self.slot_bytes, wanted.slot_bytes),
            (
                "index records",
                self.record_capacity,
                wanted.record_capacity,
            ),
        ];
        pairs
            .into_iter()
            .find(|(_, a, b)| a != b)
            .map(|(name, a, b)| field(name, a.to_string(), b.to_string()))
    }
}

/// The shard directory of a run directory, created (with its `/dev/shm` target and the
/// `shards` symlink for [`StorageKind::Shm`]) if needed.
pub fn prepare_shard_dir(run_dir: &Path, storage: StorageKind) -> Result<PathBuf, StoreOpenError> {
    let link = run_dir.join("shards");
    match storage {
        StorageKind::Dir => {
            if link.is_symlink() {
                return Err(StoreOpenError::Mismatch {
                    dir: link,
                    field: "replay.storage",
                    stored: "shm (a symlink to /dev/shm)".into(),
                    configured: "dir".into(),
                });
            }
            std::fs::create_dir_all(&link).map_err(io_err(&link))?;
            Ok(link)
        }
        StorageKind::Shm => {
            let canonical = run_dir.canonicalize().map_err(io_err(run_dir))?;
            let hash = xxhash_rust::xxh3::xxh3_64(canonical.as_os_str().as_encoded_bytes());
            let target = PathBuf::from(format!("{SHM_SHARDS_PREFIX}{hash:016x}"));
            std::fs::create_dir_all(&target).map_err(io_err(&target))?;
            // A back-reference, so `remove_orphans` can tell when the run directory is gone.
            let back = target.join(RUN_DIR_FILE);
            std::fs::write(&back, canonical.as_os_str().as_encoded_bytes())
                .map_err(io_err(&back))?;
            if link.is_symlink() {
                let current = std::fs::read_link(&link).map_err(io_err(&link))?;
                if current != target {
                    std::fs::remove_file(&link).map_err(io_err(&link))?;
                    std::os::unix::fs::symlink(&target, &link).map_err(io_err(&link))?;
                }
            } else if link.exists() {
                return Err(StoreOpenError::Mismatch {
                    dir: link,
                    field: "replay.storage",
                    stored: "dir (a directory in the run directory)".into(),
                    configured: "shm".into(),
                });
            } else {
                std::os::unix::fs::symlink(&target, &link).map_err(io_err(&link))?;
            }
            Ok(target)
        }
    }
}

/// Where shared-memory shard directories live, and their name prefix.
const SHM_SHARDS_PREFIX: &str = "/dev/shm/sacnav-shards-";
/// File in a shared-memory shard directory naming its run directory.
const RUN_DIR_FILE: &str = "run-dir";

/// Removes the `/dev/shm` shard directories whose run directory no longer exists and that no
/// replay is writing. Returns the directories removed.
pub fn remove_orphans() -> std::io::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    let (parent, prefix) = SHM_SHARDS_PREFIX
        .rsplit_once('/')
        .unwrap_or(("/dev/shm", "sacnav-shards-"));
    for entry in std::fs::read_dir(parent)?.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(prefix) {
            continue;
        }
        let dir = entry.path();
        // Without a back-reference the directory is being created right now: leave it.
        let Ok(owner) = std::fs::read(dir.join(RUN_DIR_FILE)) else {
            continue;
        };
        let run_dir = PathBuf::from(String::from_utf8_lossy(&owner).into_owned());
        if run_dir.is_dir() || writer_is_running(&dir) {
            continue;
        }
        std::fs::remove_dir_all(&dir)?;
        removed.push(dir);
        // The run's iceoryx2 leftovers (its processes are gone with the directory).
        if let Ok(run) = sacnav_shared::RunIpc::for_canonical_dir(&run_dir) {
            for path in run.leftover_files() {
                if std::fs::remove_file(&path).is_ok() {
                    removed.push(path);
                }
            }
        }
    }
    Ok(removed)
}

/// Whether a replay holds the writer lock of shard directory `dir`.
pub fn writer_is_running(dir: &Path) -> bool {
    let Ok(file) = File::open(dir.join("writer.lock")) else {
        return false;
    };
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a descriptor we own; the lock (if taken) is released when `file` drops.
    unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) != 0 }
}

/// The shard directory of an existing run directory.
pub fn existing_shard_dir(run_dir: &Path) -> Result<PathBuf, StoreOpenError> {
    let dir = run_dir.join("shards");
    if dir.join(INDEX_FILE).is_file() {
        Ok(dir)
    } else if dir.join(INDEX_FILE).exists() || dir.is_dir() || dir.is_symlink() || run_dir.is_dir()
    {
        Err(StoreOpenError::Missing(run_dir.to_path_buf()))
    } else {
        Err(StoreOpenError::Io {
            path: run_dir.to_path_buf(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        })
    }
}

/// Removes a run's shard files (and the `/dev/shm` directory behind the symlink).
pub fn remove_store(run_dir: &Path) -> std::io::Result<()> {
    let link = run_dir.join("shards");
    if link.is_symlink() {
        let target = std::fs::read_link(&link)?;
        if target.exists() {
            std::fs::remove_dir_all(&target)?;
        }
        std::fs::remove_file(&link)
    } else if link.exists() {
        std::fs::remove_dir_all(&link)
    } else {
        Ok(())
    }
}

/// The store's counters, as the writer last published them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StoreCounters {
    /// Frames in live (committed, not evicted) unrolls.
    pub live_frames: u64,
    /// Live unrolls.
    pub live_unrolls: u64,
    /// Unrolls committed over the store's life.
    pub committed_unrolls: u64,
    /// Frames committed over the store's life.
    pub committed_frames: u64,
    /// Unrolls evicted over the store's life.
    pub evicted_unrolls: u64,
}

enum Region {
    Ro(#[allow(dead_code)] Mmap),
    Rw(#[allow(dead_code)] MmapMut),
}

/// The mapped files of a store. Raw pointers into the mappings, which it owns.
pub(crate) struct StoreMap {
    geometry: StoreGeometry,
    layout: FrameLayout,
    dir: PathBuf,
    index: *mut u8,
    shards: Vec<*mut u8>,
    _regions: Vec<Region>,
}

impl std::fmt::Debug for StoreMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoreMap")
            .field("dir", &self.dir)
            .field("geometry", &self.geometry)
            .finish()
    }
}

// SAFETY: the pointers point into mappings owned by the same struct; they stay valid until it
// drops, and all shared mutation goes through atomics or the single-writer discipline
// documented on `ShardStore`.
unsafe impl Send for StoreMap {}

fn reserve(file: &File, path: &Path, bytes: u64) -> Result<(), StoreOpenError> {
    file.set_len(bytes).map_err(io_err(path))?;
    // Reserve the blocks now so a full file system is an error here, not a SIGBUS later.
    // SAFETY: `file` is an open descriptor; posix_fallocate only reads its arguments.
    let rc = unsafe {
        use std::os::fd::AsRawFd;
        libc::posix_fallocate(file.as_raw_fd(), 0, bytes as libc::off_t)
    };
    if rc != 0 {
        return Err(StoreOpenError::NoSpace {
            path: path.to_path_buf(),
            bytes,
            source: std::io::Error::from_raw_os_error(rc),
        });
    }
    Ok(())
}

fn map_rw(path: &Path, bytes: u64, create: bool) -> Result<MmapMut, StoreOpenError> {
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(create)
        .truncate(false)
        .open(path)
        .map_err(io_err(path))?;
    if create {
        reserve(&file, path, bytes)?;
    }
    let len = file.metadata().map_err(io_err(path))?.len();
    if len != bytes {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: format!("size {len} bytes, expected {bytes}"),
        });
    }
    // SAFETY: the store files belong to this run; only the single replay writer maps them
    // writable (enforced by the replay's lock file), readers map them read-only.
    unsafe { MmapOptions::new().populate().map_mut(&file) }.map_err(io_err(path))
}

fn map_ro(path: &Path) -> Result<Mmap, StoreOpenError> {
    let file = File::open(path).map_err(io_err(path))?;
    // SAFETY: read-only mapping; the writer changes contents concurrently, which every reader
    // guards with the record seqlock and reads through raw pointers and atomics only.
    unsafe { MmapOptions::new().populate().map(&file) }.map_err(io_err(path))
}

fn read_index_header(path: &Path, bytes: &[u8]) -> Result<IndexHeader, StoreOpenError> {
    if bytes.len() < HEADER_BYTES {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "too short".into(),
        });
    }
    let h: IndexHeader = bytemuck::pod_read_unaligned(&bytes[..size_of::<IndexHeader>()]);
    if h.magic != INDEX_MAGIC {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "bad magic".into(),
        });
    }
    if h.format_version != FORMAT_VERSION || h.record_bytes as usize != RECORD_BYTES {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                h.format_version
            ),
        });
    }
    Ok(h)
}

fn check_shard_header(
    path: &Path,
    bytes: &[u8],
    g: &StoreGeometry,
    i: u32,
) -> Result<(), StoreOpenError> {
    let h: ShardHeader = bytemuck::pod_read_unaligned(&bytes[..size_of::<ShardHeader>()]);
    let expected = g.shard_header(i);
    if bytemuck::bytes_of(&h) != bytemuck::bytes_of(&expected) {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "shard header does not match the index".into(),
        });
    }
    Ok(())
}

impl StoreMap {
    /// Opens the store in `dir` for writing, creating it if absent. Returns the map and whether
    /// it already existed.
    pub(crate) fn open_rw(
        dir: &Path,
        wanted: &StoreGeometry,
    ) -> Result<(Self, bool), StoreOpenError> {
        let index_path = dir.join(INDEX_FILE);
        let existed = index_path.exists();
        let mut regions = Vec::new();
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
            index_map = map_rw(&tmp, wanted.index_bytes(), true)?;
            let header = wanted.index_header();
            index_map[..size_of::<IndexHeader>()].copy_from_slice(bytemuck::bytes_of(&header));
            for i in 0..wanted.shard_count {
                let path = dir.join(shard_file(i));
                let _ = std::fs::remove_file(&path);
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
        regions.push(Region::Rw(index_map));
        let mut shards = Vec::new();
        for i in 0..wanted.shard_count {
            let path = dir.join(shard_file(i));
            let mut map = map_rw(&path, wanted.shard_bytes(), false)?;
            check_shard_header(&path, &map, wanted, i)?;
            shards.push(map.as_mut_ptr());
            regions.push(Region::Rw(map));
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
            _regions: regions,
        };
        Ok((map, existed))
    }

    /// Opens the store in `dir` read-only, taking its geometry from the index.
    pub(crate) fn open_ro(dir: &Path) -> Result<Self, StoreOpenError> {
        let index_path = dir.join(INDEX_FILE);
        let index_map = map_ro(&index_path)?;
        let h = read_index_header(&index_path, &index_map)?;
        let geometry = StoreGeometry::from_index_header(&h);
        let layout = FrameLayout::new(&geometry.layout).map_err(|e| StoreOpenError::NotAStore {
            path: index_path.clone(),
            reason: format!("stored layout is invalid: {e}"),
        })?;
        if layout.hash() != geometry.layout_hash
            || layout.frame_bytes() as u64 != geometry.slot_bytes
        {
            return Err(StoreOpenError::NotAStore {
                path: index_path,
                reason: format!(
                    "stored layout {} does not match its hash {:016x}",
                    layout.describe(),
                    geometry.layout_hash
                ),
            });
        }
        if index_map.len() as u64 != geometry.index_bytes() {
            return Err(StoreOpenError::NotAStore {
                path: index_path,
                reason: format!(
                    "size {} bytes, expected {}",
                    index_map.len(),
                    geometry.index_bytes()
                ),
            });
        }
        let mut regions = Vec::new();
        let index = index_map.as_ptr() as *mut u8;
        regions.push(Region::Ro(index_map));
        let mut shards = Vec::new();
        for i in 0..geometry.shard_count {
            let path = dir.join(shard_file(i));
            let map = map_ro(&path)?;
            if map.len() as u64 != geometry.shard_bytes() {
                return Err(StoreOpenError::NotAStore {
                    path,
                    reason: format!(
                        "size {} bytes, expected {}",
                        map.len(),
                        geometry.shard_bytes()
                    ),
                });
            }
            check_shard_header(&path, &map, &geometry, i)?;
            shards.push(map.as_ptr() as *mut u8);
            regions.push(Region::Ro(map));
        }
        Ok(Self {
            geometry,
            layout,
            dir: dir.to_path_buf(),
            index,
            shards,
            _regions: regions,
        })
    }

    pub(crate) fn geometry(&self) -> &StoreGeometry {
        &self.geometry
    }

    pub(crate) fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    /// A snapshot of the counters in the index header.
    pub(crate) fn counters(&self) -> StoreCounters {
        let load = |field| self.header_atomic(field).load(Ordering::Relaxed);
        StoreCounters {
            live_frames: load(index_field::LIVE_FRAMES),
            live_unrolls: load(index_field::LIVE_UNROLLS),
            committed_unrolls: load(index_field::COMMIT_COUNT),
            committed_frames: load(index_field::COMMITTED_FRAMES),
            evicted_unrolls: load(index_field::EVICTED_UNROLLS),
        }
    }

    /// The atomic u64 at byte `offset` of the index header.
    pub(crate) fn header_atomic(&self, offset: usize) -> &AtomicU64 {
        debug_assert!(offset.is_multiple_of(8) && offset + 8 <= size_of::<IndexHeader>());
        // SAFETY: the mapping is page-aligned and outlives `&self`; `offset` is 8-aligned inside
        // the header; every process accesses these fields atomically only.
        unsafe { AtomicU64::from_ptr(self.index.add(offset) as *mut u64) }
    }

    /// Pointer to record `idx` (`< record_capacity`).
    pub(crate) fn record_ptr(&self, idx: u64) -> *mut UnrollRecord {
        debug_assert!(idx < self.geometry.record_capacity);
        // SAFETY: idx < record_capacity, and the mapping holds HEADER_BYTES + capacity records.
        unsafe { self.index.add(HEADER_BYTES + idx as usize * RECORD_BYTES) as *mut UnrollRecord }
    }

    /// The seqlock word of record `idx`.
    pub(crate) fn record_gen(&self, idx: u64) -> &AtomicU64 {
        // SAFETY: records are 512-byte aligned within a page-aligned mapping; the generation
        // word is accessed atomically by every process.
        unsafe {
            AtomicU64::from_ptr((self.record_ptr(idx) as *mut u8).add(RECORD_GEN) as *mut u64)
        }
    }

    /// Pointer to the first byte of global slot `slot` (`< total_slots`).
    pub(crate) fn slot_ptr(&self, slot: u64) -> *mut u8 {
        let g = &self.geometry;
        debug_assert!(slot < g.total_slots());
        let shard = (slot / g.slots_per_shard) as usize;
        let local = slot % g.slots_per_shard;
        // SAFETY: shard < shard_count and local < slots_per_shard, so the offset lies inside
        // the shard mapping of HEADER_BYTES + slots_per_shard * slot_bytes bytes.
        unsafe { self.shards[shard].add(HEADER_BYTES + (local * g.slot_bytes) as usize) }
    }
}
