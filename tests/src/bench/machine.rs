//! The machine's own figures: memcpy bandwidth and the last-level cache.

use std::path::Path;
use std::time::Instant;

/// Size of the last-level cache, from sysfs.
pub fn last_level_cache_bytes() -> Option<u64> {
    let base = Path::new("/sys/devices/system/cpu/cpu0/cache");
    let mut best = None;
    for entry in std::fs::read_dir(base).ok()?.flatten() {
        let Ok(text) = std::fs::read_to_string(entry.path().join("size")) else {
            continue;
        };
        let text = text.trim();
        let (num, mult) = match text.strip_suffix('K') {
            Some(n) => (n, 1u64 << 10),
            None => match text.strip_suffix('M') {
                Some(n) => (n, 1 << 20),
                None => (text, 1),
            },
        };
        let Ok(n) = num.parse::<u64>() else { continue };
        let bytes = n * mult;
        best = best.max(Some(bytes));
    }
    best
}

/// GB/s of frame-sized copies from a small, cache-resident ring (like a collector's sample
/// pool) into a destination as large as the replay's shards: the copy the replay makes.
pub fn memcpy_gbps(frame_bytes: usize, capacity: usize) -> f64 {
    let src = vec![0x5Au8; 4 << 20];
    let mut dst = vec![0u8; capacity];
    let nsrc = src.len() / frame_bytes;
    let ndst = capacity / frame_bytes;
    let mut best: f64 = 0.0;
    for _pass in 0..4 {
        let start = Instant::now();
        for i in 0..ndst {
            let s = (i % nsrc) * frame_bytes;
            let d = i * frame_bytes;
            dst[d..d + frame_bytes].copy_from_slice(&src[s..s + frame_bytes]);
        }
        std::hint::black_box(&mut dst);
        best = best.max((ndst * frame_bytes) as f64 / start.elapsed().as_secs_f64() / 1e9);
    }
    best
}
