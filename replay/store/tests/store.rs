//! The replay store and crop sampler, in one process: commits, uniform crops, padding,
//! eviction order, crash recovery, corruption and concurrent overwrites.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use sacnav_shared::{Config, CropBatch, CropStarts, FrameHeader, SyntheticFrames, frame_checksum};
use sacnav_store::format::UnrollFlags;
use sacnav_store::{CropSampler, OpenUnroll, ShardStore, committed_unrolls, verify_run_dir};

fn config(capacity_mib: u64, width: u32) -> Config {
    Config::from_toml(
        &format!(
            "[layout]\nwidth = {width}\nheight = {width}\n[replay]\nstorage = \"dir\"\ncapacity_mib = {capacity_mib}\nshard_count = 2\nmax_collectors = 2\n"
        ),
        "test",
    )
    .expect("config")
}

/// Writes an unroll of `len` synthetic frames of (collector, episode) from `first_step`.
fn push_unroll(
    store: &mut ShardStore,
    collector: u32,
    episode: u64,
    first_step: u32,
    len: u32,
) -> OpenUnroll {
    let layout = store.layout().clone();
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let synth = SyntheticFrames::new(&layout);
    let mut unroll = OpenUnroll::new(collector, episode, first_step);
    for step in first_step..first_step + len {
        let mut h = FrameHeader::default();
        synth.write(collector, episode, step, first_step + len, &mut h, body);
        store.push_frame(&mut unroll, &h, body).expect("push");
    }
    unroll
}

fn commit(store: &mut ShardStore, collector: u32, episode: u64, len: u32) -> u64 {
    let u = push_unroll(store, collector, episode, 0, len);
    store
        .commit(u, UnrollFlags::EPISODE_END)
        .expect("non-empty")
}

/// Checks that every valid step of every crop is the frame its provenance names.
fn assert_crops_intact(batch: &CropBatch, layout: &sacnav_shared::FrameLayout) {
    for b in 0..batch.batch() {
        let info = batch.crops[b];
        for t in 0..batch.crop_len() {
            let i = b * batch.crop_len() + t;
            if batch.valid[i] == 0 {
                assert!(t as u32 >= info.len);
                continue;
            }
            let h = batch.headers[i];
            assert_eq!(
                (h.collector_id, h.episode_id, h.step),
                (
                    info.collector_id,
                    info.episode_id,
                    info.first_step + t as u32
                )
            );
            assert_eq!(
                frame_checksum(&h, &batch.body_of(layout, b, t)),
                h.checksum,
                "torn frame in crop {info:?}"
            );
        }
    }
}

#[test]
fn crops_are_uniform_over_positions_and_short_unrolls_are_padded() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(16, 8);
    let (mut store, rec) = ShardStore::open(dir.path(), &cfg).expect("open");
    assert!(!rec.existed);
    // Positions for T = 20: 1, 21, 81, 1 (the last padded).
    let lens = [20u32, 40, 100, 5];
    let seqs: Vec<u64> = lens
        .iter()
        .enumerate()
        .map(|(i, &l)| commit(&mut store, 1, i as u64, l))
        .collect();
    let mut sampler = CropSampler::open(dir.path(), Some(&cfg.layout), 3).expect("sampler");
    let mut batch = CropBatch::new(&cfg.layout, 64, 20);
    let mut per_unroll: HashMap<u64, u64> = HashMap::new();
    let mut offsets = vec![0u64; 81];
    let rounds = 400;
    for _ in 0..rounds {
        sampler.sample(&mut batch).expect("sample");
        assert_crops_intact(&batch, &cfg.layout);
        for c in &batch.crops {
            *per_unroll.entry(c.seq).or_default() += 1;
            if c.seq == seqs[2] {
                offsets[c.first_step as usize] += 1;
            }
            if c.seq == seqs[3] {
                assert_eq!((c.first_step, c.len), (0, 5));
                assert!(c.ends_unroll);
            } else {
                assert_eq!(c.len, 20);
            }
        }
    }
    let n = (rounds * 64) as f64;
    for (seq, positions) in seqs.iter().zip([1.0, 21.0, 81.0, 1.0]) {
        let expected = n * positions / 104.0;
        let got = *per_unroll.get(seq).unwrap_or(&0) as f64;
        // Binomial standard deviation, with a 5-sigma band.
        let sd = (expected * (1.0 - positions / 104.0)).sqrt();
        assert!(
            (got - expected).abs() < 5.0 * sd + 1.0,
            "unroll {seq}: {got} crops, expected {expected:.0}"
        );
    }
    let mean = offsets.iter().sum::<u64>() as f64 / 81.0;
    for (o, &count) in offsets.iter().enumerate() {
        assert!(
            (count as f64 - mean).abs() < 5.0 * mean.sqrt() + 1.0,
            "offset {o}: {count} vs mean {mean:.0}"
        );
    }
    // The padded positions of the short unroll are zero.
    let b = batch.crops.iter().position(|c| c.seq == seqs[3]);
    if let Some(b) = b {
        for t in 5..20 {
            let i = b * 20 + t;
            assert_eq!(batch.valid[i], 0);
            assert_eq!(batch.headers[i], FrameHeader::default());
            assert!(batch.body_of(&cfg.layout, b, t).iter().all(|&x| x == 0));
        }
    }
}

#[test]
fn crops_starting_at_every_step_give_an_unroll_end_the_weight_of_its_middle() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(16, 8);
    let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
    let long = commit(&mut store, 1, 0, 40);
    let short = commit(&mut store, 1, 1, 5);
    // Crops of 10 steps, the first 3 of them burn-in: 37 starts in the long unroll, 2 in the
    // short one (a crop must keep one step past its burn-in).
    let mut sampler = CropSampler::open(dir.path(), Some(&cfg.layout), 5)
        .expect("sampler")
        .with_starts(CropStarts::EveryStep, 3);
    let mut batch = CropBatch::new(&cfg.layout, 64, 10);
    // How many crops hold each step of the long unroll, and where the short one's start.
    let mut covered = [0u64; 40];
    let mut short_starts = [0u64; 5];
    let rounds = 300;
    for _ in 0..rounds {
        sampler.sample(&mut batch).expect("sample");
        assert_crops_intact(&batch, &cfg.layout);
        for c in &batch.crops {
            assert!(c.len > 3, "{c:?} has no step past its burn-in");
            if c.seq == long {
                assert!(c.first_step <= 36, "{c:?}");
                assert_eq!(c.ends_unroll, c.first_step + c.len == 40, "{c:?}");
                for s in c.first_step..c.first_step + c.len {
                    covered[s as usize] += 1;
                }
            } else {
                assert_eq!(c.seq, short);
                short_starts[c.first_step as usize] += 1;
            }
        }
    }
    let n = (rounds * 64) as f64;
    // Per start: n / 39 crops. A step at or past the 10th is held by the crops of 10 starts,
    // the last ones included (the last by the 7 starts 30..=36, which reach it padded);
    // the first step by one.
    let per_start = n / 39.0;
    let band = |expected: f64| 5.0 * expected.sqrt() + 1.0;
    for (step, expected) in [(0, 1.0), (20, 10.0), (36, 10.0), (39, 7.0)] {
        let expected = per_start * expected;
        let got = covered[step] as f64;
        assert!(
            (got - expected).abs() < band(expected),
            "step {step}: in {got} crops, expected {expected:.0}"
        );
    }
    assert_eq!(short_starts[2..], [0, 0, 0]);
    for got in &short_starts[..2] {
        assert!(
            (*got as f64 - per_start).abs() < band(per_start),
            "{short_starts:?}"
        );
    }
}

#[test]
fn eviction_removes_the_oldest_unrolls_first() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(2, 16);
    let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
    let total = store.total_slots();
    let mut committed = 0;
    for ep in 0..(3 * total / 37) {
        commit(&mut store, 0, ep, 37);
        committed += 1;
        assert!(store.counters().live_frames <= total);
    }
    assert!(store.counters().evicted_unrolls > 0);
    let live = committed_unrolls(dir.path()).expect("list");
    // Live unrolls are exactly the newest ones, in one contiguous run of sequence numbers.
    let first = live.first().expect("some live").seq;
    assert_eq!(live.last().map(|u| u.seq), Some(committed - 1));
    assert_eq!(live.len() as u64, committed - first);
    assert!(
        live.len() as u64 >= total / 37 - 2,
        "{} live of {} slots",
        live.len(),
        total
    );
    let report = verify_run_dir(dir.path()).expect("verify");
    assert!(report.is_clean(), "{report:?}");
    assert_eq!(report.frames, store.counters().live_frames);
    let mut sampler = CropSampler::open(dir.path(), Some(&cfg.layout), 9).expect("sampler");
    let mut batch = CropBatch::new(&cfg.layout, 16, 20);
    for _ in 0..50 {
        sampler.sample(&mut batch).expect("sample");
        assert!(batch.crops.iter().all(|c| c.seq >= first));
        assert_crops_intact(&batch, &cfg.layout);
    }
}

#[test]
fn reopening_recovers_committed_unrolls_and_drops_open_ones() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(8, 16);
    let before;
    {
        let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
        for ep in 0..5 {
            commit(&mut store, 2, ep, 10 + ep as u32 * 7);
        }
        // Frames of an unroll that was never committed, as a replay killed mid-unroll leaves.
        let open = push_unroll(&mut store, 2, 99, 0, 30);
        std::mem::forget(open);
        before = committed_unrolls(dir.path()).expect("list");
        // Dropping the store without committing is what SIGKILL does to the files.
    }
    let (mut store, rec) = ShardStore::open(dir.path(), &cfg).expect("reopen");
    assert!(rec.existed);
    assert_eq!(
        (rec.unrolls, rec.frames, rec.discarded),
        (5, 10 + 17 + 24 + 31 + 38, 0)
    );
    assert_eq!(committed_unrolls(dir.path()).expect("list"), before);
    // New commits continue the sequence and never reuse a live unroll's slots.
    let seq = commit(&mut store, 2, 100, 50);
    assert_eq!(seq, 5);
    assert!(verify_run_dir(dir.path()).expect("verify").is_clean());
    assert!(
        committed_unrolls(dir.path())
            .expect("list")
            .iter()
            .all(|u| u.episode_id != 99)
    );
}

fn corrupt_first_frame_of(dir: &Path) {
    // Slot 0 of shard 0 holds the first frame written; flip a byte of its body.
    let path = dir.join("shards").join("shard-0000.snv");
    let mut bytes = std::fs::read(&path).expect("read shard");
    let at = sacnav_store::format::HEADER_BYTES + FrameHeader::SIZE + 17;
    bytes[at] ^= 0xFF;
    std::fs::write(&path, bytes).expect("write shard");
}

#[test]
fn verify_finds_a_corrupted_frame_and_recovery_drops_its_unroll() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(8, 16);
    {
        let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
        for ep in 0..4 {
            commit(&mut store, 0, ep, 25);
        }
    }
    corrupt_first_frame_of(dir.path());
    let report = verify_run_dir(dir.path()).expect("verify");
    assert_eq!((report.unrolls, report.bad_frames), (4, 1), "{report:?}");
    assert!(!report.is_clean());
    {
        let (store, rec) = ShardStore::open(dir.path(), &cfg).expect("reopen");
        assert_eq!((rec.unrolls, rec.discarded), (3, 1));
        // The discarded unroll counts as evicted: commit count = evicted + live.
        let c = store.counters();
        assert_eq!(
            (c.committed_unrolls, c.evicted_unrolls, c.live_unrolls),
            (4, 1, 3)
        );
    }
    let report = verify_run_dir(dir.path()).expect("verify");
    assert!(
        report.is_clean() && report.counters_checked && report.unrolls == 3,
        "{report:?}"
    );
}

#[test]
fn a_store_refuses_another_layout_and_a_second_writer() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(8, 16);
    let (store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
    let second = ShardStore::open(dir.path(), &cfg).expect_err("second writer");
    assert!(second.to_string().contains("another replay"), "{second}");
    drop(store);
    let err = ShardStore::open(dir.path(), &config(8, 32)).expect_err("other layout");
    let text = err.to_string();
    assert!(text.contains("16x16") && text.contains("32x32"), "{text}");
    let err =
        CropSampler::open(dir.path(), Some(&config(8, 32).layout), 1).expect_err("sampler layout");
    assert!(err.to_string().contains("32x32"), "{err}");
}

#[test]
fn crops_read_during_overwrites_are_never_torn() {
    let dir = tempfile::tempdir().expect("tmp");
    // A tiny store: the writer laps it many times while the reader copies crops.
    let cfg = config(2, 16);
    let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
    for ep in 0..10 {
        commit(&mut store, 1, ep, 60);
    }
    let stop = Arc::new(AtomicBool::new(false));
    let writer_stop = Arc::clone(&stop);
    let writer = std::thread::spawn(move || {
        let mut ep = 10;
        while !writer_stop.load(Ordering::Relaxed) {
            commit(&mut store, 1, ep, 20 + (ep % 80) as u32);
            ep += 1;
        }
        store.counters().evicted_unrolls
    });
    let mut sampler = CropSampler::open(dir.path(), Some(&cfg.layout), 5).expect("sampler");
    let mut batch = CropBatch::new(&cfg.layout, 8, 20);
    // Keep reading until the writer has overwritten crops mid-copy many times.
    let mut rounds = 0;
    while sampler.stats().torn < 50 && rounds < 200_000 {
        sampler.sample(&mut batch).expect("sample");
        assert_crops_intact(&batch, &cfg.layout);
        rounds += 1;
    }
    stop.store(true, Ordering::Relaxed);
    let stats = sampler.stats();
    let evicted = writer.join().expect("writer");
    assert!(evicted > 100, "writer evicted only {evicted} unrolls");
    assert!(
        stats.torn >= 50,
        "overwrites during a copy were never seen: {stats:?}"
    );
}

/// Byte offset in `index.snv` of field `offset` of record `idx`.
fn record_at(idx: usize, offset: usize) -> usize {
    sacnav_store::format::HEADER_BYTES + idx * sacnav_store::format::RECORD_BYTES + offset
}

/// Overwrites bytes of `file` of the store of `dir` at `at`.
fn patch(dir: &Path, file: &str, at: usize, bytes: &[u8]) {
    let path = dir.join("shards").join(file);
    let mut all = std::fs::read(&path).expect("read store file");
    all[at..at + bytes.len()].copy_from_slice(bytes);
    std::fs::write(&path, all).expect("write store file");
}

#[test]
fn an_index_whose_longest_unroll_exceeds_a_record_is_not_a_store() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = config(8, 16);
    {
        let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
        commit(&mut store, 1, 0, 20);
    }
    // The header's `max_unroll` (offset 12): one slot more than a record holds.
    let beyond = sacnav_shared::MAX_UNROLL_LIMIT + 1;
    patch(dir.path(), "index.snv", 12, &beyond.to_le_bytes());
    let err = ShardStore::open(dir.path(), &cfg).expect_err("a record cannot hold it");
    let text = err.to_string();
    assert!(
        text.contains("longest unroll 117 outside 1..=116"),
        "{text}"
    );
    let err = verify_run_dir(dir.path()).expect_err("read-only too");
    assert!(err.to_string().contains("longest unroll 117"), "{err}");
}

/// A corruption of the store of a run directory.
type Corruption<'a> = Box<dyn Fn(&Path) + 'a>;

#[test]
fn verify_names_each_kind_of_corruption_of_a_closed_store() {
    let index = "index.snv";
    let header_flags = 6;
    // Each case: its name, the problem kind verify must report, and the corruption.
    let cases: [(&str, &str, Corruption<'_>); 8] = [
        (
            "a committed record's generation zeroed",
            "never_written",
            Box::new(|d| patch(d, index, record_at(1, 0), &0u64.to_le_bytes())),
        ),
        (
            "an unused slot entry set to 0",
            "unused_slot_entry",
            Box::new(|d| patch(d, index, record_at(0, 40 + 4 * 20), &0u32.to_le_bytes())),
        ),
        (
            "a sequence number that belongs at another index",
            "record_sequence",
            Box::new(|d| patch(d, index, record_at(2, 8), &3u64.to_le_bytes())),
        ),
        (
            "two flag bits",
            "record_flags",
            Box::new(|d| patch(d, index, record_at(0, 36), &3u32.to_le_bytes())),
        ),
        (
            "cut at max_unroll although its last frame ends the episode",
            "record_flags",
            Box::new(|d| patch(d, index, record_at(3, 36), &2u32.to_le_bytes())),
        ),
        (
            "one frame more in live unrolls than the records hold",
            "counters",
            Box::new(|d| {
                let at = sacnav_store::format::index_field::LIVE_FRAMES;
                patch(d, index, at, &(20 + 20 + 20 + 20 + 1u64).to_le_bytes());
            }),
        ),
        (
            "step 0 flagged bumped",
            "bumped_flag",
            Box::new(move |d| {
                let at = sacnav_store::format::HEADER_BYTES + header_flags;
                let start = sacnav_shared::FrameFlags::EPISODE_START;
                let bumped = sacnav_shared::FrameFlags::BUMPED;
                patch(d, "shard-0000.snv", at, &(start | bumped).to_le_bytes());
            }),
        ),
        (
            "a slot claimed by two records",
            "shared_slot",
            Box::new(|d| {
                let path = d.join("shards").join(index);
                let all = std::fs::read(path).expect("index");
                let first = record_at(0, 40);
                let slot: [u8; 4] = all[first..first + 4].try_into().expect("4 bytes");
                patch(d, index, record_at(1, 40), &slot);
            }),
        ),
    ];
    let cfg = config(8, 16);
    for (what, kind, corrupt) in &cases {
        let dir = tempfile::tempdir().expect("tmp");
        {
            let (mut store, _) = ShardStore::open(dir.path(), &cfg).expect("open");
            for ep in 0..4 {
                commit(&mut store, 1, ep, 20);
            }
        }
        let clean = verify_run_dir(dir.path()).expect("verify");
        assert!(clean.is_clean() && clean.counters_checked, "{clean:?}");
        assert_eq!((clean.unrolls, clean.frames), (4, 80));
        corrupt(dir.path());
        let report = verify_run_dir(dir.path()).expect("verify");
        assert!(!report.is_clean(), "{what}: not found: {report:?}");
        assert!(
            report.problems_by_kind.get(*kind).copied() >= Some(1),
            "{what}: no {kind} problem in {report:?}"
        );
        assert!(
            report.problems.iter().any(|p| p.starts_with(kind)),
            "{what}: {report:?}"
        );
    }
}

#[test]
fn a_store_larger_than_its_file_systems_free_space_is_refused_before_any_file_is_made() {
    let dir = tempfile::tempdir().expect("tmp");
    // 16 TiB: more than any test machine's disk has free.
    let asked = 16u64 << 20;
    let err = ShardStore::open(dir.path(), &config(asked, 16)).expect_err("too large");
    assert!(
        matches!(err, sacnav_store::StoreOpenError::TooLarge { .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains(&format!("replay.capacity_mib = {asked}")) && text.contains("MiB free"),
        "{text}"
    );
    let shards = dir.path().join("shards");
    let made: Vec<_> = std::fs::read_dir(&shards)
        .expect("shard dir")
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .filter(|n| n != "writer.lock")
        .collect();
    assert!(made.is_empty(), "files made: {made:?}");
    // The same directory takes a store that fits.
    let (store, _) = ShardStore::open(dir.path(), &config(8, 16)).expect("a store that fits");
    assert!(store.total_slots() > 0);
}
