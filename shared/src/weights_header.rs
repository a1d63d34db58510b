//! The header of a published policy-weights blob.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Precedes the bytes of the actor's weights (a burn record) that the learner publishes.
/// Collectors use a blob only if its magic, length and checksum hold and its `config_hash`
/// is theirs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Pod, Zeroable, ZeroCopySend)]
pub struct WeightsHeader {
    /// [`WeightsHeader::MAGIC`].
    pub magic: u32,
    /// Reserved, zero.
    pub reserved0: u32,
    /// Version: the learner's update count when it published.
    pub version: u64,
    /// Bytes of the record.
    pub bytes: u64,
    /// XXH3-64 of the record bytes.
    pub checksum: u64,
    /// Hash of what shapes the network (layout, modalities, preset): a collector refuses a
    /// blob for another network.
    pub config_hash: u64,
    /// Reserved, zero.
    pub reserved: [u64; 3],
}

const _: () = assert!(size_of::<WeightsHeader>() == 64);

impl WeightsHeader {
    /// `SNVW`.
    pub const MAGIC: u32 = u32::from_le_bytes(*b"SNVW");

    /// A header for `record` at `version` for networks of `config_hash`.
    pub fn new(version: u64, record: &[u8], config_hash: u64) -> Self {
        Self {
            magic: Self::MAGIC,
            reserved0: 0,
            version,
            bytes: record.len() as u64,
            checksum: xxhash_rust::xxh3::xxh3_64(record),
            config_hash,
            reserved: [0; 3],
        }
    }

    /// Whether `record` is the blob this header describes, for networks of `config_hash`.
    pub fn matches(&self, record: &[u8], config_hash: u64) -> bool {
        self.magic == Self::MAGIC
            && self.bytes == record.len() as u64
            && self.config_hash == config_hash
            && self.checksum == xxhash_rust::xxh3::xxh3_64(record)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blob_matches_only_its_bytes_and_network() {
        let blob = b"weights of some network".to_vec();
        let h = WeightsHeader::new(7, &blob, 42);
        assert!(h.matches(&blob, 42));
        assert!(!h.matches(&blob, 43), "another network");
        let mut torn = blob.clone();
        torn[3] ^= 1;
        assert!(!h.matches(&torn, 42), "changed bytes");
        assert!(!h.matches(&blob[..10], 42), "cut short");
        let mut bad = h;
        bad.magic = 0;
        assert!(!bad.matches(&blob, 42));
    }
}
