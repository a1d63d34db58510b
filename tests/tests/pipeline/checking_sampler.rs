//! A reader in another thread that checks every sampled step against the synthetic frame it
//! must be.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use sacnav_shared::CropBatch;
use sacnav_shared::{Config, FrameHeader, SyntheticFrames, episode_len};
use sacnav_store::{CropSampler, SampleError};

/// Reads crops continuously from another process's store and checks every valid step against
/// the synthetic frame it must be, byte for byte. Returns (crops checked, torn crops).
pub fn checking_sampler(
    dir: std::path::PathBuf,
    config: Config,
    stop: Arc<AtomicBool>,
    checked: Arc<AtomicU64>,
) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let layout = config.layout.clone();
        let (min, max) = (
            config.collector.episode_len_min,
            config.collector.episode_len_max,
        );
        let mut torn = 0;
        let synth = SyntheticFrames::new(&layout);
        let mut sampler = None;
        let mut batch = CropBatch::new(&layout, 8, 20);
        let mut expect_body = vec![0u64; layout.body_bytes() / 8];
        while !stop.load(Ordering::Relaxed) {
            let Some(s) = sampler.as_mut() else {
                sampler = CropSampler::open(&dir, Some(&layout), 11).ok();
                std::thread::sleep(Duration::from_millis(20));
                continue;
            };
            match s.sample(&mut batch) {
                Ok(()) => {}
                Err(SampleError::Empty) => {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                }
                Err(e) => panic!("sampling failed: {e}"),
            }
            for b in 0..batch.batch() {
                let info = batch.crops[b];
                for t in 0..batch.crop_len() {
                    let i = b * batch.crop_len() + t;
                    let valid = (t as u32) < info.len;
                    assert_eq!(
                        batch.valid[i] == 1,
                        valid,
                        "validity mask of crop {info:?} step {t}"
                    );
                    if !valid {
                        assert!(
                            batch.headers[i] == FrameHeader::default(),
                            "padding not zeroed"
                        );
                        continue;
                    }
                    let h = batch.headers[i];
                    let step = info.first_step + t as u32;
                    let len = episode_len(info.collector_id, info.episode_id, min, max);
                    let mut want = FrameHeader::default();
                    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut expect_body);
                    synth.write(
                        info.collector_id,
                        info.episode_id,
                        step,
                        len,
                        &mut want,
                        body,
                    );
                    if h != want || batch.body_of(&layout, b, t) != *body {
                        torn += 1;
                    }
                }
                checked.fetch_add(1, Ordering::Relaxed);
            }
        }
        torn
    })
}
