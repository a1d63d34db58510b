//! The on-disk structures of a replay store (documented byte by byte in `replay/store/FORMAT.md`).

use bytemuck::{Pod, Zeroable};

/// Bytes reserved for the header of every store file; data starts at this offset.
pub const HEADER_BYTES: usize = 4096;
/// Size of one unroll record in the index.
pub const RECORD_BYTES: usize = 512;
/// Slot ids one record holds: the longest unroll, `sacnav_shared::MAX_UNROLL_LIMIT`.
pub const RECORD_SLOTS: usize = sacnav_shared::MAX_UNROLL_LIMIT as usize;
/// Version of the store format.
pub const FORMAT_VERSION: u32 = 2;
/// Magic of `index.snv`.
pub const INDEX_MAGIC: [u8; 8] = *b"SNVINDX1";
/// Magic of `shard-NNNN.snv`.
pub const SHARD_MAGIC: [u8; 8] = *b"SNVSHRD1";
/// Bytes of the layout description kept in the index header.
pub const LAYOUT_DESC_BYTES: usize = 448;

/// Name of the index file.
pub const INDEX_FILE: &str = "index.snv";
/// Name of the writer's lock file (an exclusive `flock` while a replay writes).
pub const WRITER_LOCK_FILE: &str = "writer.lock";
/// Name of the file in a `/dev/shm` shard directory that holds its run directory's path.
pub const RUN_DIR_FILE: &str = "run-dir";

/// Name of shard file `i`.
pub fn shard_file(i: u32) -> String {
    format!("shard-{i:04}.snv")
}

/// Byte offsets of the atomically updated fields of [`IndexHeader`].
pub mod index_field {
    /// Next global slot to allocate.
    pub const WRITE_CURSOR: usize = 56;
    /// Unrolls ever committed; the next commit gets this sequence number.
    pub const COMMIT_COUNT: usize = 64;
    /// Lowest sequence number that may still be live.
    pub const LIVE_LO: usize = 72;
    /// Unrolls evicted so far.
    pub const EVICTED_UNROLLS: usize = 80;
    /// Frames ever committed.
    pub const COMMITTED_FRAMES: usize = 88;
    /// Frames in live unrolls.
    pub const LIVE_FRAMES: usize = 96;
    /// Live unrolls.
    pub const LIVE_UNROLLS: usize = 104;
}

/// Header of `index.snv` (first 640 of its [`HEADER_BYTES`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct IndexHeader {
    /// [`INDEX_MAGIC`].
    pub magic: [u8; 8],
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Longest unroll, steps.
    pub max_unroll: u32,
    /// Frame layout hash.
    pub layout_hash: u64,
    /// Bytes per frame slot.
    pub slot_bytes: u64,
    /// Slots per shard file.
    pub slots_per_shard: u64,
    /// Number of shard files.
    pub shard_count: u32,
    /// [`RECORD_BYTES`].
    pub record_bytes: u32,
    /// Records in the index.
    pub record_capacity: u64,
    /// See [`index_field::WRITE_CURSOR`].
    pub write_cursor: u64,
    /// See [`index_field::COMMIT_COUNT`].
    pub commit_count: u64,
    /// See [`index_field::LIVE_LO`].
    pub live_lo: u64,
    /// See [`index_field::EVICTED_UNROLLS`].
    pub evicted_unrolls: u64,
    /// See [`index_field::COMMITTED_FRAMES`].
    pub committed_frames: u64,
    /// See [`index_field::LIVE_FRAMES`].
    pub live_frames: u64,
    /// See [`index_field::LIVE_UNROLLS`].
    pub live_unrolls: u64,
    /// Frame layout version.
    pub layout_version: u32,
    /// Bytes used in `layout_desc`.
    pub layout_desc_len: u32,
    /// Image width of the frame layout.
    pub layout_width: u32,
    /// Image height of the frame layout.
    pub layout_height: u32,
    /// Modalities of the frame layout: bit 0 RGB, 1 depth, 2 mask, 3 LiDAR.
    pub layout_modalities: u32,
    /// Floats of the state vector of the frame layout (0: none).
    pub layout_state: u32,
    /// Reserved, zero.
    pub reserved: [u64; 7],
    /// The layout description (UTF-8), zero-padded.
    pub layout_desc: [u8; LAYOUT_DESC_BYTES],
}

const _: () = assert!(size_of::<IndexHeader>() == 640);
const _: () =
    assert!(core::mem::offset_of!(IndexHeader, write_cursor) == index_field::WRITE_CURSOR);
const _: () =
    assert!(core::mem::offset_of!(IndexHeader, live_unrolls) == index_field::LIVE_UNROLLS);
const _: () = assert!(core::mem::offset_of!(IndexHeader, layout_version) == 112);
const _: () = assert!(core::mem::offset_of!(IndexHeader, layout_modalities) == 128);
const _: () = assert!(core::mem::offset_of!(IndexHeader, layout_desc) == 192);

impl IndexHeader {
    /// The stored layout description.
    pub fn layout_desc(&self) -> String {
        let n = (self.layout_desc_len as usize).min(LAYOUT_DESC_BYTES);
        String::from_utf8_lossy(&self.layout_desc[..n]).into_owned()
    }
}

/// Header of each shard file (first 64 of its [`HEADER_BYTES`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ShardHeader {
    /// [`SHARD_MAGIC`].
    pub magic: [u8; 8],
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// This shard's index.
    pub shard_index: u32,
    /// Number of shard files.
    pub shard_count: u32,
    /// Reserved, zero.
    pub reserved0: u32,
    /// Frame layout hash.
    pub layout_hash: u64,
    /// Bytes per frame slot.
    pub slot_bytes: u64,
    /// Slots in this shard.
    pub slots_per_shard: u64,
    /// Reserved, zero.
    pub reserved1: [u64; 2],
}

const _: () = assert!(size_of::<ShardHeader>() == 64);
const _: () = assert!(core::mem::offset_of!(ShardHeader, layout_hash) == 24);

/// Bits of [`UnrollRecord::flags`].
#[derive(Debug, Clone, Copy)]
pub struct UnrollFlags;

impl UnrollFlags {
    /// The unroll's last frame ends its episode (terminal or truncated).
    pub const EPISODE_END: u32 = 1 << 0;
    /// Cut at `max_unroll` steps; the episode continues in the collector's next unroll.
    pub const CUT_LENGTH: u32 = 1 << 1;
    /// Cut because its stream ended (collector gone, replay shutdown, or a broken sequence).
    pub const CUT_STREAM: u32 = 1 << 2;
}

/// Byte offset of [`UnrollRecord::gen`] within a record (the seqlock word).
pub const RECORD_GEN: usize = 0;

/// Whether a record with this seqlock generation is live (committed, not evicted).
pub fn is_live(generation: u64) -> bool {
    generation != 0 && generation.is_multiple_of(2)
}

/// One committed unroll in the index: [`RECORD_BYTES`] bytes.
///
/// `gen` is a seqlock: even and non-zero while the record is live, odd while it is being
/// written or after it was evicted, zero if never used.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct UnrollRecord {
    /// Seqlock generation.
    pub generation: u64,
    /// Commit sequence number (the record sits at index `seq % record_capacity`).
    pub seq: u64,
    /// Episode id of the frames.
    pub episode_id: u64,
    /// Collector id of the frames.
    pub collector_id: u32,
    /// Number of frames, `1..=max_unroll`.
    pub len: u32,
    /// Step index of the first frame.
    pub first_step: u32,
    /// [`UnrollFlags`] bits.
    pub flags: u32,
    /// Global slot ids of the frames, in step order; unused entries are `u32::MAX`.
    pub slots: [u32; RECORD_SLOTS],
    /// Reserved, zero.
    pub reserved: u64,
}

const _: () = assert!(size_of::<UnrollRecord>() == RECORD_BYTES);
const _: () = assert!(core::mem::offset_of!(UnrollRecord, slots) == 40);
