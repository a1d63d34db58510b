//! The fixed shape of a store: slots, shards, records, derived from the configuration or read
//! back from an index header.

use std::path::Path;

use sacnav_shared::{Config, FrameLayout, LayoutConfig};

use crate::format::{
    FORMAT_VERSION, HEADER_BYTES, INDEX_MAGIC, IndexHeader, LAYOUT_DESC_BYTES, RECORD_BYTES,
    SHARD_MAGIC, ShardHeader,
};
use crate::store_open_error::StoreOpenError;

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
        let total = config.total_slots();
        Self {
            layout: config.layout.config().clone(),
            layout_hash: config.layout.hash(),
            layout_version: FrameLayout::VERSION,
            layout_desc: config.layout.describe(),
            slot_bytes: config.layout.frame_bytes() as u64,
            slots_per_shard: config.slots_per_shard(),
            shard_count: config.replay.shard_count,
            max_unroll: config.replay.max_unroll,
            record_capacity: total,
        }
    }

    /// Slots over all shards.
    pub fn total_slots(&self) -> u64 {
        self.slots_per_shard * u64::from(self.shard_count)
    }

    pub(crate) fn index_bytes(&self) -> u64 {
        HEADER_BYTES as u64 + self.record_capacity * RECORD_BYTES as u64
    }

    pub(crate) fn shard_bytes(&self) -> u64 {
        HEADER_BYTES as u64 + self.slots_per_shard * self.slot_bytes
    }

    pub(crate) fn from_index_header(h: &IndexHeader) -> Self {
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

    pub(crate) fn index_header(&self) -> IndexHeader {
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

    pub(crate) fn shard_header(&self, shard_index: u32) -> ShardHeader {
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
    pub(crate) fn mismatch(&self, wanted: &Self, dir: &Path) -> Option<StoreOpenError> {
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
