//! `sacnav-replay verify`: checks every committed frame, every record of the index and the
//! index's counters against what `FORMAT.md` states.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::Ordering;

use sacnav_shared::FrameFlags;
use serde::Serialize;

use crate::format::{UnrollFlags, index_field};
use crate::shard_dir::{existing_shard_dir, writer_is_running};
use crate::store_check::{RecordCheck, check_record};
use crate::store_map::StoreMap;
use crate::store_open_error::StoreOpenError;
use crate::store_read::StoreRead;

/// Most problems listed by name in a report.
const MAX_LISTED: usize = 20;

/// The kinds of problem `verify` finds, each a rule of `FORMAT.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum VerifyProblem {
    /// A frame fails its checks (magic, layout, collector, episode and step, finite floats,
    /// checksum).
    BadFrame,
    /// A frame's bumped flag is not the previous step's collision flag.
    BumpedFlag,
    /// A record's length or a slot entry is out of range.
    MalformedRecord,
    /// Two live records claim one slot.
    SharedSlot,
    /// A record below the commit count (and the capacity) has generation 0: a committed
    /// unroll vanished without being evicted.
    NeverWritten,
    /// A slot entry past a record's length is not 0xFFFFFFFF.
    UnusedSlotEntry,
    /// A record's sequence number does not map to its index or lies outside
    /// `[live_lo, commit count)`.
    RecordSequence,
    /// A record's flags are not exactly one known bit, or disagree with its last frame.
    RecordFlags,
    /// The index header's counters disagree with each other or with the records.
    Counters,
}

impl VerifyProblem {
    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::BadFrame => "bad_frame",
            Self::BumpedFlag => "bumped_flag",
            Self::MalformedRecord => "malformed_record",
            Self::SharedSlot => "shared_slot",
            Self::NeverWritten => "never_written",
            Self::UnusedSlotEntry => "unused_slot_entry",
            Self::RecordSequence => "record_sequence",
            Self::RecordFlags => "record_flags",
            Self::Counters => "counters",
        }
    }
}

/// The result of checking a store.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct VerifyReport {
    /// Committed unrolls checked.
    pub unrolls: u64,
    /// Frames in them.
    pub frames: u64,
    /// Frames that fail their checks (checksum, header, sequence).
    pub bad_frames: u64,
    /// Records with a problem of their own (malformed, a shared slot, never written, an unused
    /// slot entry, their sequence number or flags).
    pub bad_records: u64,
    /// Records rewritten by a running replay while being checked (not errors).
    pub changed: u64,
    /// Whether the index counters were checked: only when no replay is writing the store.
    pub counters_checked: bool,
    /// Problems by kind ([`VerifyProblem::name`]); a kind with none is left out.
    pub problems_by_kind: BTreeMap<&'static str, u64>,
    /// The first problems found, described.
    pub problems: Vec<String>,
}

impl VerifyReport {
    /// Whether nothing is wrong.
    pub fn is_clean(&self) -> bool {
        self.problems_by_kind.is_empty()
    }

    /// Counts `n` problems of `kind`, described by `text` (listed while there is room).
    fn note(&mut self, kind: VerifyProblem, n: u64, text: impl FnOnce() -> String) {
        *self.problems_by_kind.entry(kind.name()).or_default() += n;
        if self.problems.len() < MAX_LISTED {
            self.problems.push(format!("{}: {}", kind.name(), text()));
        }
    }
}

/// Checks the store of run directory `run_dir` (read-only; safe while a replay writes it, the
/// counters then left unchecked).
pub fn verify_run_dir(run_dir: &Path) -> Result<VerifyReport, StoreOpenError> {
    let dir = existing_shard_dir(run_dir)?;
    let map = StoreMap::open(&dir)?;
    let quiet = !writer_is_running(&dir);
    let layout = map.layout().clone();
    let g = map.geometry().clone();
    let capacity = g.record_capacity;
    let header = |field| map.header_load(field, Ordering::Acquire);
    // Read before the scan: every record below it was written before the scan began, and no
    // live record can have a sequence number below live_lo as it was then.
    let (commit_before, live_lo) = (
        header(index_field::COMMIT_COUNT),
        header(index_field::LIVE_LO),
    );
    let mut report = VerifyReport {
        counters_checked: quiet,
        ..VerifyReport::default()
    };
    let mut owner = vec![u64::MAX; g.total_slots() as usize];
    let mut live = Vec::new();
    for idx in 0..capacity {
        if idx < commit_before.min(capacity) && map.record_gen_load(idx, Ordering::Acquire) == 0 {
            report.bad_records += 1;
            report.note(VerifyProblem::NeverWritten, 1, || {
                format!(
                    "record {idx} is below the commit count {commit_before} but was never written"
                )
            });
            continue;
        }
        match check_record(&map, &layout, idx) {
            RecordCheck::Dead => {}
            RecordCheck::Changed => report.changed += 1,
            RecordCheck::Malformed(text) => {
                report.bad_records += 1;
                report.note(VerifyProblem::MalformedRecord, 1, || text);
            }
            RecordCheck::Live {
                record,
                bad_frames,
                last_flags,
                bump_mismatches,
                ..
            } => {
                report.unrolls += 1;
                report.frames += u64::from(record.len);
                report.bad_frames += u64::from(bad_frames);
                let what = format!(
                    "record {idx} (seq {}, collector {}, episode {})",
                    record.seq, record.collector_id, record.episode_id
                );
                if bad_frames > 0 {
                    report.note(VerifyProblem::BadFrame, bad_frames.into(), || {
                        format!("{what}: {bad_frames} bad frames")
                    });
                }
                if bump_mismatches > 0 {
                    report.note(VerifyProblem::BumpedFlag, bump_mismatches.into(), || {
                        format!(
                            "{what}: {bump_mismatches} frames whose bumped flag is not the previous step's collision"
                        )
                    });
                }
                let mut bad = false;
                let len = record.len as usize;
                if let Some(k) = record.slots[len..].iter().position(|&s| s != u32::MAX) {
                    bad = true;
                    let entry = record.slots[len + k];
                    report.note(VerifyProblem::UnusedSlotEntry, 1, || {
                        format!(
                            "{what}: unused slot entry {} is {entry:#x}, not 0xffffffff",
                            len + k
                        )
                    });
                }
                if record.seq % capacity != idx || record.seq < live_lo {
                    bad = true;
                    report.note(VerifyProblem::RecordSequence, 1, || {
                        format!(
                            "{what}: its sequence number belongs at index {} and must not be below live_lo {live_lo}",
                            record.seq % capacity
                        )
                    });
                }
                let kinds =
                    UnrollFlags::EPISODE_END | UnrollFlags::CUT_LENGTH | UnrollFlags::CUT_STREAM;
                let ends = last_flags & (FrameFlags::TERMINAL | FrameFlags::TRUNCATED) != 0;
                let flags = record.flags;
                if flags & !kinds != 0
                    || flags.count_ones() != 1
                    || (flags == UnrollFlags::EPISODE_END) != ends
                {
                    bad = true;
                    report.note(VerifyProblem::RecordFlags, 1, || {
                        format!(
                            "{what}: flags {flags:#x} (one of 0x1, 0x2, 0x4 expected) with a last frame that {} its episode",
                            if ends { "ends" } else { "does not end" }
                        )
                    });
                }
                let mut shared = false;
                for &s in &record.slots[..len] {
                    let o = &mut owner[s as usize];
                    if *o != u64::MAX {
                        shared = true;
                    }
                    *o = idx;
                }
                if shared {
                    bad = true;
                    report.note(VerifyProblem::SharedSlot, 1, || {
                        format!("{what} shares a slot with another live record")
                    });
                }
                live.push((idx, record.seq, u64::from(record.len), bad));
            }
        }
    }
    // Sequence numbers above the commit count as it is now were never handed out.
    let commit = header(index_field::COMMIT_COUNT);
    for (idx, seq, _, bad) in &mut live {
        if *seq >= commit {
            *bad = true;
            report.note(VerifyProblem::RecordSequence, 1, || {
                format!(
                    "record {idx}: sequence number {seq} is not below the commit count {commit}"
                )
            });
        }
    }
    report.bad_records += live.iter().filter(|l| l.3).count() as u64;
    if quiet {
        check_counters(&map, &live, &mut report);
    }
    Ok(report)
}

/// The counters of a store no replay writes against each other and against its live records
/// (`(index, seq, len, has a problem)` each).
fn check_counters(map: &StoreMap, live: &[(u64, u64, u64, bool)], report: &mut VerifyReport) {
    let c = map.counters();
    let frames: u64 = live.iter().map(|l| l.2).sum();
    let unrolls = live.len() as u64;
    let mut wrong = Vec::new();
    if c.committed_unrolls != c.evicted_unrolls + c.live_unrolls {
        wrong.push(format!(
            "commit count {} is not evicted {} + live {}",
            c.committed_unrolls, c.evicted_unrolls, c.live_unrolls
        ));
    }
    if c.live_unrolls != unrolls {
        wrong.push(format!(
            "live unrolls {} but {unrolls} live records",
            c.live_unrolls
        ));
    }
    if c.live_frames != frames {
        wrong.push(format!(
            "frames in live unrolls {} but the live records hold {frames}",
            c.live_frames
        ));
    }
    if c.committed_frames < c.live_frames {
        wrong.push(format!(
            "frames committed {} below frames in live unrolls {}",
            c.committed_frames, c.live_frames
        ));
    }
    for text in wrong {
        report.note(VerifyProblem::Counters, 1, || text);
    }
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
    /// XXH3 over the stored frame headers (which carry the frame checksums).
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
            ..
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
