//! Batched simulated environments against single ones (the camera runs on a GPU or on Mesa's
//! lavapipe; `.ci/run` installs it).

#![allow(clippy::unwrap_used)]

use sacnav_collector::{FrameSource, PolicyKind, SimBatch, SimSource};
use sacnav_shared::{Config, FrameHeader, FrameLayout, validate_frame};

fn body_for(layout: &FrameLayout) -> Vec<u64> {
    vec![0u64; layout.body_bytes() / 8]
}

#[test]
fn a_batch_of_environments_publishes_what_single_environments_would() {
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let lanes = 4u32;
    let mut batch = SimBatch::new(&config, 10, lanes, 7, PolicyKind::Random, true).unwrap();
    assert_eq!(batch.len(), lanes as usize);
    let mut singles: Vec<SimSource> = (0..lanes)
        .map(|k| {
            SimSource::new(&config, 10 + k, 7, PolicyKind::Random)
                .with_camera()
                .unwrap()
        })
        .collect();
    let mut storages: Vec<Vec<u64>> = (0..lanes).map(|_| body_for(&layout)).collect();
    let mut one = body_for(&layout);
    let (mut image_pixels, mut image_off, mut episodes_started) = (0usize, 0usize, 0usize);
    // 130 steps: every lane finishes its first 100-step episode (or succeeds) and starts another.
    for _ in 0..130 {
        let mut headers = vec![<FrameHeader as bytemuck::Zeroable>::zeroed(); lanes as usize];
        {
            let mut bodies: Vec<&mut [u8]> = storages
                .iter_mut()
                .map(|s| bytemuck::cast_slice_mut::<u64, u8>(s))
                .collect();
            batch.step(&mut headers, &mut bodies).unwrap();
        }
        for (k, single) in singles.iter_mut().enumerate() {
            single.advance().unwrap();
            let mut h = <FrameHeader as bytemuck::Zeroable>::zeroed();
            let body: &mut [u8] = bytemuck::cast_slice_mut(&mut one);
            single.write(&mut h, body);
            let tiled: &[u8] = bytemuck::cast_slice(&storages[k]);
            validate_frame(&layout, 10 + k as u32, &headers[k], tiled).unwrap();
            assert_eq!(headers[k].collector_id, 10 + k as u32);
            episodes_started += usize::from(headers[k].step == 0);
            // The same episode, step, action, reward, pose and flags, bit for bit.
            let (mut a, mut b) = (headers[k], h);
            a.checksum = 0;
            b.checksum = 0;
            assert_eq!(bytemuck::bytes_of(&a), bytemuck::bytes_of(&b), "lane {k}");
            let (tv, sv) = (layout.body(tiled), layout.body(body));
            assert_eq!(
                bytemuck::cast_slice::<_, u8>(tv.lidar().unwrap()),
                bytemuck::cast_slice::<_, u8>(sv.lidar().unwrap())
            );
            // Images drawn at another place of the target may move an edge pixel.
            image_pixels += sv.mask().unwrap().len();
            image_off += tv
                .mask()
                .unwrap()
                .iter()
                .zip(sv.mask().unwrap())
                .zip(tv.depth().unwrap().iter().zip(sv.depth().unwrap()))
                .filter(|((m, n), (d, e))| m != n || (*d - *e).abs() > 1e-3 * d.abs().max(1.0))
                .count();
        }
    }
    assert!(
        episodes_started >= 2 * lanes as usize,
        "{episodes_started} episode starts"
    );
    assert!(
        image_off * 100 < image_pixels,
        "{image_off} of {image_pixels} pixels differ between tiled and single views"
    );
}
