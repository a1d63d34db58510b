//! Per-frame validation: everything a receiver checks before it trusts a frame.

use crate::checksum::frame_checksum;
use crate::header::{FrameFlags, FrameHeader, NUM_GOAL_CLASSES};
use crate::layout::{FrameLayout, Modality};

/// Why a frame was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// The header does not start with [`FrameHeader::MAGIC`].
    #[error("bad magic {found:#010x} (expected {:#010x})", FrameHeader::MAGIC)]
    Magic {
        /// What the header holds.
        found: u32,
    },
    /// The frame was written for another layout.
    #[error(
        "frame layout v{found_version} hash {found_hash:016x} does not match this run's layout {expected}"
    )]
    Layout {
        /// Layout version in the frame.
        found_version: u16,
        /// Layout hash in the frame.
        found_hash: u64,
        /// This run's layout, described.
        expected: String,
    },
    /// The body has the wrong length.
    #[error("body is {found} bytes, the layout needs {expected}")]
    BodyLength {
        /// Bytes received.
        found: usize,
        /// Bytes the layout needs.
        expected: usize,
    },
    /// The header names another collector than the service it came through.
    #[error("frame claims collector {found} but came from collector {expected}")]
    CollectorId {
        /// Id in the header.
        found: u32,
        /// Id of the service.
        expected: u32,
    },
    /// Goal class outside `0..9`.
    #[error("goal class {0} is outside 0..{NUM_GOAL_CLASSES}")]
    GoalClass(u32),
    /// Undefined flag bits, or `EPISODE_START` on a step other than 0.
    #[error("bad flags {flags:#06x} at step {step}")]
    Flags {
        /// Flag bits.
        flags: u16,
        /// Step index.
        step: u32,
    },
    /// A NaN or infinite value in a float field.
    #[error("non-finite float in {0}")]
    NonFinite(&'static str),
    /// The frame checksum (over the header and the body) does not match.
    #[error("frame checksum {found:016x} does not match the header's {expected:016x}")]
    Checksum {
        /// Checksum of the received body.
        found: u64,
        /// Checksum in the header.
        expected: u64,
    },
}

/// Checks one frame: magic, layout version and hash, body length, collector id, goal class,
/// flags, finite floats (header, depth, LiDAR) and the frame checksum (header and body).
///
/// Step continuity needs the previous frame of the same collector and is checked by the replay.
pub fn validate_frame(
    layout: &FrameLayout,
    collector_id: u32,
    header: &FrameHeader,
    body: &[u8],
) -> Result<(), FrameError> {
    if header.magic != FrameHeader::MAGIC {
        return Err(FrameError::Magic {
            found: header.magic,
        });
    }
    if header.layout_version != FrameLayout::VERSION || header.layout_hash != layout.hash() {
        return Err(FrameError::Layout {
            found_version: header.layout_version,
            found_hash: header.layout_hash,
            expected: layout.to_string(),
        });
    }
    if body.len() != layout.body_bytes() {
        return Err(FrameError::BodyLength {
            found: body.len(),
            expected: layout.body_bytes(),
        });
    }
    if header.collector_id != collector_id {
        return Err(FrameError::CollectorId {
            found: header.collector_id,
            expected: collector_id,
        });
    }
    if header.goal_class >= NUM_GOAL_CLASSES {
        return Err(FrameError::GoalClass(header.goal_class));
    }
    if header.flags & !FrameFlags::ALL != 0
        || (header.has(FrameFlags::EPISODE_START) != (header.step == 0))
    {
        return Err(FrameError::Flags {
            flags: header.flags,
            step: header.step,
        });
    }
    if !all_finite(&header.floats()) {
        return Err(FrameError::NonFinite("header"));
    }
    let found = frame_checksum(header, body);
    if found != header.checksum {
        return Err(FrameError::Checksum {
            found,
            expected: header.checksum,
        });
    }
    for (modality, name) in [
        (Modality::Depth, "depth"),
        (Modality::Lidar, "lidar"),
        (Modality::State, "state"),
    ] {
        if let Some(range) = layout.range(modality) {
            let floats: &[f32] = bytemuck::cast_slice(&body[range]);
            if !all_finite(floats) {
                return Err(FrameError::NonFinite(name));
            }
        }
    }
    Ok(())
}

/// True when no value is NaN or infinite (all exponent bits set), checked on the raw bits so
/// the loop vectorises.
fn all_finite(values: &[f32]) -> bool {
    const EXP: u32 = 0x7F80_0000;
    values.chunks(64).all(|chunk| {
        chunk
            .iter()
            .fold(true, |ok, v| ok & (v.to_bits() & EXP != EXP))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::LayoutConfig;

    fn good(layout: &FrameLayout) -> (FrameHeader, Vec<u8>) {
        let mut header = FrameHeader::new(layout);
        header.collector_id = 2;
        header.goal_class = 8;
        header.step = 0;
        header.flags = FrameFlags::EPISODE_START;
        let mut body = vec![0u8; layout.body_bytes()];
        layout.body_mut(&mut body).depth_mut().unwrap()[3] = 1.5;
        header.checksum = frame_checksum(&header, &body);
        (header, body)
    }

    #[test]
    fn every_field_is_checked() {
        let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
        let (header, body) = good(&layout);
        assert_eq!(validate_frame(&layout, 2, &header, &body), Ok(()));

        let mut h = header;
        h.magic ^= 1;
        assert!(matches!(
            validate_frame(&layout, 2, &h, &body),
            Err(FrameError::Magic { .. })
        ));
        let mut h = header;
        h.layout_hash ^= 1;
        let err = validate_frame(&layout, 2, &h, &body).unwrap_err();
        assert!(err.to_string().contains("64x64"), "{err}");
        assert!(matches!(
            validate_frame(&layout, 3, &header, &body),
            Err(FrameError::CollectorId { .. })
        ));
        let mut h = header;
        h.goal_class = 9;
        assert_eq!(
            validate_frame(&layout, 2, &h, &body),
            Err(FrameError::GoalClass(9))
        );
        let mut h = header;
        h.step = 4;
        assert!(matches!(
            validate_frame(&layout, 2, &h, &body),
            Err(FrameError::Flags { .. })
        ));
        let mut h = header;
        h.reward = f32::NAN;
        assert_eq!(
            validate_frame(&layout, 2, &h, &body),
            Err(FrameError::NonFinite("header"))
        );
        let mut b = body.clone();
        b[100] ^= 0x40;
        assert!(matches!(
            validate_frame(&layout, 2, &header, &b),
            Err(FrameError::Checksum { .. })
        ));
        let mut b = body.clone();
        layout.body_mut(&mut b).lidar_mut().unwrap()[7][1] = f32::INFINITY;
        let mut h = header;
        h.checksum = frame_checksum(&h, &b);
        assert_eq!(
            validate_frame(&layout, 2, &h, &b),
            Err(FrameError::NonFinite("lidar"))
        );
        assert!(matches!(
            validate_frame(&layout, 2, &header, &body[..64]),
            Err(FrameError::BodyLength { .. })
        ));
    }
}
