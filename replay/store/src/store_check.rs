//! Checking one index record and its frames: shared by recovery, `verify` and tests.

use std::sync::atomic::{Ordering, fence};

use sacnav_shared::{FrameError, FrameFlags, FrameHeader, FrameLayout, validate_frame};

use crate::format::{UnrollRecord, is_live};
use crate::store_read::StoreRead;

/// What one record holds.
#[derive(Debug, Clone)]
pub(crate) enum RecordCheck {
    /// Never used, being written, or evicted.
    Dead,
    /// Committed; `bad_frames` of its frames fail their checks.
    Live {
        /// A copy of the record.
        record: Box<UnrollRecord>,
        /// Frames that failed.
        bad_frames: u32,
        /// XXH3 over the stored frame headers (which carry the frame checksums).
        digest: u64,
        /// Flags of the last frame.
        last_flags: u16,
        /// Frames whose bumped flag is not the previous frame's collision flag (or that are
        /// bumped at step 0).
        bump_mismatches: u32,
    },
    /// Committed, but the record itself is malformed.
    Malformed(String),
    /// Rewritten by the writer while being checked.
    Changed,
}

/// Why a stored frame is bad.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoredFrameError {
    /// It fails the per-frame checks.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// It is not the frame the record says sits there.
    #[error(
        "expected collector {collector} episode {episode} step {step}, found collector {found_collector} episode {found_episode} step {found_step}"
    )]
    Sequence {
        /// Expected collector.
        collector: u32,
        /// Expected episode.
        episode: u64,
        /// Expected step.
        step: u32,
        /// Found collector.
        found_collector: u32,
        /// Found episode.
        found_episode: u64,
        /// Found step.
        found_step: u32,
    },
}

/// Checks a frame stored in a slot (its `header`, read from the slot, and `body`) against
/// what its record says.
pub(crate) fn check_stored_frame(
    layout: &FrameLayout,
    header: &FrameHeader,
    body: &[u8],
    collector: u32,
    episode: u64,
    step: u32,
) -> Result<(), StoredFrameError> {
    validate_frame(layout, collector, header, body)?;
    if header.episode_id != episode || header.step != step {
        return Err(StoredFrameError::Sequence {
            collector,
            episode,
            step,
            found_collector: header.collector_id,
            found_episode: header.episode_id,
            found_step: header.step,
        });
    }
    Ok(())
}

/// Checks record `idx` and every frame it references. Reading is guarded by the record's
/// seqlock, so it is safe while the writer runs.
pub(crate) fn check_record(map: &impl StoreRead, layout: &FrameLayout, idx: u64) -> RecordCheck {
    let generation = map.record_gen_load(idx, Ordering::Acquire);
    if !is_live(generation) {
        return RecordCheck::Dead;
    }
    // SAFETY: idx < record_capacity (callers iterate over the index); the copy may race with the
    // writer, which the generation re-check below detects.
    let record = unsafe { std::ptr::read_volatile(map.record_ptr(idx)) };
    let g = map.geometry();
    // At most RECORD_SLOTS: the index header was checked when the store was opened.
    let max = g.max_unroll as usize;
    let result = if record.len == 0 || record.len as usize > max {
        RecordCheck::Malformed(format!(
            "record {idx}: length {} outside 1..={max}",
            record.len
        ))
    } else if let Some(s) = record.slots[..record.len as usize]
        .iter()
        .find(|&&s| u64::from(s) >= g.total_slots())
    {
        RecordCheck::Malformed(format!(
            "record {idx}: slot {s} beyond the {} slots",
            g.total_slots()
        ))
    } else {
        // u64 storage keeps the float views of the body aligned.
        let mut storage = vec![0u64; g.slot_bytes as usize / 8];
        let frame: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
        let mut bad = 0;
        let mut digest = xxhash_rust::xxh3::Xxh3::new();
        let (mut last_flags, mut bump_mismatches) = (0u16, 0u32);
        for (i, &slot) in record.slots[..record.len as usize].iter().enumerate() {
            // SAFETY: slot < total_slots (checked above), and the slot holds slot_bytes bytes.
            unsafe {
                std::ptr::copy_nonoverlapping(
                    map.slot_ptr(u64::from(slot)),
                    frame.as_mut_ptr(),
                    frame.len(),
                );
            }
            let (h, body) = frame.split_at(FrameHeader::SIZE);
            digest.update(h);
            let header: FrameHeader = bytemuck::pod_read_unaligned(h);
            let bumped = header.flags & FrameFlags::BUMPED != 0;
            let collided_before = i > 0 && last_flags & FrameFlags::COLLISION != 0;
            // The first frame's predecessor may sit in an evicted unroll: only step 0 is known.
            if (i > 0 || header.step == 0) && bumped != collided_before {
                bump_mismatches += 1;
            }
            last_flags = header.flags;
            let step = record.first_step.wrapping_add(i as u32);
            if check_stored_frame(
                layout,
                &header,
                body,
                record.collector_id,
                record.episode_id,
                step,
            )
            .is_err()
            {
                bad += 1;
            }
        }
        RecordCheck::Live {
            record: Box::new(record),
            bad_frames: bad,
            digest: digest.digest(),
            last_flags,
            bump_mismatches,
        }
    };
    fence(Ordering::Acquire);
    if map.record_gen_load(idx, Ordering::Relaxed) != generation {
        return RecordCheck::Changed;
    }
    result
}
