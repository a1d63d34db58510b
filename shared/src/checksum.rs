//! Frame body checksum.

/// Checksum of a frame body: XXH3-64 over every body byte (padding included).
///
/// Collectors store it in [`crate::FrameHeader::body_checksum`]; the replay and `verify` recompute
/// it. XXH3 runs at tens of GB/s on one core, so validating costs little next to the copy.
pub fn body_checksum(body: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(body)
}
