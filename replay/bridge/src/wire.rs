//! What travels through zenoh: a frame as its header bytes then its body bytes, and a weights
//! blob as its header bytes then the record, both unchanged.

use sacnav_shared::{FrameHeader, WeightsHeader};

/// Why received bytes are not a frame or a weights blob of this run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// A frame of another length than this run's layout makes.
    #[error("a frame of {found} bytes arrived; this run's layout makes frames of {expected}")]
    FrameLength {
        /// Bytes received.
        found: usize,
        /// Header and body bytes of the layout.
        expected: usize,
    },
    /// A weights message shorter than its header, or whose record fails its header's checks.
    #[error("a weights blob of {0} bytes failed its header's length or checksum")]
    Weights(usize),
}

/// The bytes of one frame as they are sent: header, then body.
pub fn frame_message(header: &FrameHeader, body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(FrameHeader::SIZE + body.len());
    out.extend_from_slice(bytemuck::bytes_of(header));
    out.extend_from_slice(body);
    out
}

/// The header (copied out, as the bytes need not be aligned) and body of a received frame of
/// `frame_bytes` bytes in all.
pub fn split_frame(bytes: &[u8], frame_bytes: usize) -> Result<(FrameHeader, &[u8]), WireError> {
    if bytes.len() != frame_bytes || bytes.len() < FrameHeader::SIZE {
        return Err(WireError::FrameLength {
            found: bytes.len(),
            expected: frame_bytes,
        });
    }
    let (header, body) = bytes.split_at(FrameHeader::SIZE);
    Ok((bytemuck::pod_read_unaligned(header), body))
}

/// The bytes of a weights blob as they are sent: header, then record.
pub fn weights_message(header: &WeightsHeader, record: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(size_of::<WeightsHeader>() + record.len());
    out.extend_from_slice(bytemuck::bytes_of(header));
    out.extend_from_slice(record);
    out
}

/// The header and record of a received weights blob, if the record is intact (the network
/// it is for is the collectors' to check).
pub fn split_weights(bytes: &[u8]) -> Result<(WeightsHeader, &[u8]), WireError> {
    let n = size_of::<WeightsHeader>();
    if bytes.len() < n {
        return Err(WireError::Weights(bytes.len()));
    }
    let (header, record) = bytes.split_at(n);
    let header: WeightsHeader = bytemuck::pod_read_unaligned(header);
    if !header.matches(record, header.config_hash) {
        return Err(WireError::Weights(bytes.len()));
    }
    Ok((header, record))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sacnav_shared::{FrameLayout, LayoutConfig, SyntheticFrames};

    #[test]
    fn frames_and_weights_cross_unchanged_and_bad_ones_are_named() {
        let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
        let mut body = vec![0u8; layout.body_bytes()];
        let mut header = FrameHeader::default();
        SyntheticFrames::new(&layout).write(3, 9, 4, 20, &mut header, &mut body);
        let bytes = frame_message(&header, &body);
        let (h, b) = split_frame(&bytes, layout.frame_bytes()).unwrap();
        assert_eq!(bytemuck::bytes_of(&h), bytemuck::bytes_of(&header));
        assert_eq!(b, &body[..]);
        assert!(sacnav_shared::validate_frame(&layout, 3, &h, b).is_ok());
        assert_eq!(
            split_frame(&bytes[1..], layout.frame_bytes()),
            Err(WireError::FrameLength {
                found: bytes.len() - 1,
                expected: layout.frame_bytes()
            })
        );

        let record = b"an actor's weights".to_vec();
        let wh = WeightsHeader::new(12, &record, 77);
        let mut msg = weights_message(&wh, &record);
        let (h, r) = split_weights(&msg).unwrap();
        assert_eq!((h, r), (wh, &record[..]));
        let last = msg.len() - 1;
        msg[last] ^= 1;
        assert!(split_weights(&msg).is_err(), "a changed record");
        assert!(split_weights(&msg[..10]).is_err(), "shorter than a header");
    }
}
