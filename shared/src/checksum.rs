//! The frame checksum.

use xxhash_rust::xxh3::{xxh3_64, xxh3_64_with_seed};

use crate::header::FrameHeader;

/// Checksum of a whole frame: XXH3-64 of every body byte (padding included), seeded with the
/// XXH3-64 of the header's 128 bytes read with [`FrameHeader::checksum`] as zero. A change to
/// any byte of the header or of the body changes it.
///
/// Collectors write it into the header last; the replay and `verify` recompute it. XXH3 runs at
/// tens of GB/s on one core, so checking costs little next to the copy.
pub fn frame_checksum(header: &FrameHeader, body: &[u8]) -> u64 {
    let mut unsealed = *header;
    unsealed.checksum = 0;
    xxh3_64_with_seed(body, xxh3_64(bytemuck::bytes_of(&unsealed)))
}
