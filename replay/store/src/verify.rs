//! `sacnav-replay verify`: checks every committed frame and the index of a store.

use std::path::Path;

use serde::Serialize;

use crate::shard_dir::existing_shard_dir;
use crate::store_check::{RecordCheck, check_record};
use crate::store_map::StoreMap;
use crate::store_open_error::StoreOpenError;
use crate::store_read::StoreRead;

/// Most problems listed by name in a report.
const MAX_LISTED: usize = 20;

/// The result of checking a store.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct VerifyReport {
    /// Committed unrolls checked.
    pub unrolls: u64,
    /// Frames in them.
    pub frames: u64,
    /// Frames that fail their checks (checksum, header, sequence).
    pub bad_frames: u64,
    /// Records that are malformed or share a slot with another record.
    pub bad_records: u64,
    /// Records rewritten by a running replay while being checked (not errors).
    pub changed: u64,
    /// The first problems found, described.
    pub problems: Vec<String>,
}

impl VerifyReport {
    /// Whether nothing is bad.
    pub fn is_clean(&self) -> bool {
        self.bad_frames == 0 && self.bad_records == 0
    }
}

/// Checks the store of run directory `run_dir` (read-only; safe while a replay writes it).
pub fn verify_run_dir(run_dir: &Path) -> Result<VerifyReport, StoreOpenError> {
    let dir = existing_shard_dir(run_dir)?;
    let map = StoreMap::open(&dir)?;
    let layout = map.layout().clone();
    let g = map.geometry().clone();
    let mut report = VerifyReport::default();
    let mut owner = vec![u64::MAX; g.total_slots() as usize];
    let note = |report: &mut VerifyReport, text: String| {
        if report.problems.len() < MAX_LISTED {
            report.problems.push(text);
        }
    };
    for idx in 0..g.record_capacity {
        match check_record(&map, &layout, idx) {
            RecordCheck::Dead => {}
            RecordCheck::Changed => report.changed += 1,
            RecordCheck::Malformed(text) => {
                report.bad_records += 1;
                note(&mut report, text);
            }
            RecordCheck::Live {
                record, bad_frames, ..
            } => {
                report.unrolls += 1;
                report.frames += u64::from(record.len);
                report.bad_frames += u64::from(bad_frames);
                if bad_frames > 0 {
                    note(
                        &mut report,
                        format!(
                            "record {idx} (seq {}, collector {}, episode {}): {bad_frames} bad frames",
                            record.seq, record.collector_id, record.episode_id
                        ),
                    );
                }
                let mut shared = false;
                for &s in &record.slots[..record.len as usize] {
                    let o = &mut owner[s as usize];
                    if *o != u64::MAX {
                        shared = true;
                    }
                    *o = idx;
                }
                if shared {
                    report.bad_records += 1;
                    note(
                        &mut report,
                        format!("record {idx} shares a slot with another live record"),
                    );
                }
            }
        }
    }
    Ok(report)
}

/// One committed unroll, as listed by [`committed_unrolls`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct UnrollSummary {
    /// Commit sequence number.
    pub seq: u64,
    /// Collector id.
    pub collector_id: u32,
    /// Episode id.
    pub episode_id: u64,
    /// Step of the first frame.
    pub first_step: u32,
    /// Frames.
    pub len: u32,
    /// `UnrollFlags` bits.
    pub flags: u32,
    /// Frames failing their checks.
    pub bad_frames: u32,
    /// XXH3 over the stored frame headers (which carry the body checksums).
    pub digest: u64,
}

/// Every committed unroll of the store of `run_dir`, in sequence order.
pub fn committed_unrolls(run_dir: &Path) -> Result<Vec<UnrollSummary>, StoreOpenError> {
    let dir = existing_shard_dir(run_dir)?;
    let map = StoreMap::open(&dir)?;
    let layout = map.layout().clone();
    let mut out = Vec::new();
    for idx in 0..map.geometry().record_capacity {
        if let RecordCheck::Live {
            record,
            bad_frames,
            digest,
        } = check_record(&map, &layout, idx)
        {
            out.push(UnrollSummary {
                seq: record.seq,
                collector_id: record.collector_id,
                episode_id: record.episode_id,
                first_step: record.first_step,
                len: record.len,
                flags: record.flags,
                bad_frames,
                digest,
            });
        }
    }
    out.sort_by_key(|u| u.seq);
    Ok(out)
}
