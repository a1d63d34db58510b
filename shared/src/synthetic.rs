//! The synthetic frame source: deterministic frames whose every byte derives from
//! (collector id, episode id, step), for measuring and crash-testing the pipeline.

use crate::checksum::frame_checksum;
use crate::header::{FrameFlags, FrameHeader};
use crate::layout::{FrameLayout, Modality};
use crate::rng::mix64;

fn frame_seed(collector_id: u32, episode_id: u64, step: u32) -> u64 {
    mix64(
        u64::from(collector_id)
            ^ mix64(episode_id ^ mix64(u64::from(step).wrapping_add(0x5AC0_0000))),
    )
}

/// Length of synthetic episode `episode_id` of `collector_id`, uniform in `min..=max`.
pub fn episode_len(collector_id: u32, episode_id: u64, min: u32, max: u32) -> u32 {
    let span = u64::from(max - min) + 1;
    min + (mix64(frame_seed(collector_id, episode_id, u32::MAX)) % span) as u32
}

fn action(seed: u64) -> [f32; 2] {
    let a = ((seed >> 8) & 0xFFFF) as f32 / 65535.0;
    let b = ((seed >> 24) & 0xFFFF) as f32 / 65535.0;
    [a * 0.5, (b - 0.5) * 2.0]
}

/// Distinct texture offsets per modality (each a multiple of 64 bytes).
const OFFSETS: usize = 64;

/// Generator of synthetic frames: the body of (collector, episode, step) is cut from fixed,
/// pre-generated textures at offsets derived from a hash of the three, and stamped with that
/// hash; the header carries actions, flags and poses derived from it too. Writing a frame is
/// a few cache-resident copies, so the source costs little next to the pipeline it measures.
#[derive(Debug, Clone)]
pub struct SyntheticFrames {
    layout: FrameLayout,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    mask: Vec<u8>,
    lidar: Vec<f32>,
}

impl SyntheticFrames {
    /// Textures for `layout` (the same for every collector and run).
    pub fn new(layout: &FrameLayout) -> Self {
        let len = |m: Modality| layout.range(m).map_or(0, |r| r.len());
        let mut state = 0x5AC_u64;
        let mut next = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            mix64(state)
        };
        let rgb = (0..len(Modality::Rgb) + 64 * OFFSETS)
            .map(|_| next() as u8)
            .collect();
        let depth = (0..len(Modality::Depth) / 4 + 16 * OFFSETS)
            .map(|_| (next() & 0x3FFF) as f32 * (1.0 / 1024.0))
            .collect();
        let mask = (0..len(Modality::Mask) + 64 * OFFSETS)
            .map(|_| (next() >> 7 & 1) as u8)
            .collect();
        let lidar = (0..len(Modality::Lidar) / 4 + 16 * OFFSETS)
            .map(|i| (i % 3) as f32 * 0.5 + (next() & 0xFFF) as f32 * (1.0 / 256.0))
            .collect();
        Self {
            layout: layout.clone(),
            rgb,
            depth,
            mask,
            lidar,
        }
    }

    /// The layout frames are written for.
    pub fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    /// Writes frame (collector, episode, step) of an episode of `len` steps: header (checksum
    /// included) and every body byte, padding zeroed.
    pub fn write(
        &self,
        collector_id: u32,
        episode_id: u64,
        step: u32,
        len: u32,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) {
        let layout = &self.layout;
        let seed = frame_seed(collector_id, episode_id, step);
        let pick = |shift: u32| ((seed >> shift) as usize) % OFFSETS;
        let mut last = 0;
        let mut stamped = false;
        for modality in Modality::ALL {
            let Some(r) = layout.range(modality) else {
                continue;
            };
            body[last..r.start].fill(0);
            let n = r.len();
            let part = &mut body[r.clone()];
            match modality {
                Modality::Rgb => part.copy_from_slice(&self.rgb[pick(0) * 64..][..n]),
                Modality::Depth => {
                    part.copy_from_slice(bytemuck::cast_slice(&self.depth[pick(8) * 16..][..n / 4]))
                }
                Modality::Mask => part.copy_from_slice(&self.mask[pick(16) * 64..][..n]),
                Modality::Lidar => part
                    .copy_from_slice(bytemuck::cast_slice(&self.lidar[pick(24) * 16..][..n / 4])),
                Modality::State => {
                    for (i, v) in part.chunks_exact_mut(4).enumerate() {
                        let x = (mix64(seed ^ i as u64) >> 40) as f32 / (1u32 << 24) as f32;
                        v.copy_from_slice(&x.to_le_bytes());
                    }
                }
            }
            if !stamped && matches!(modality, Modality::Rgb | Modality::Mask) && n >= 8 {
                // Make every body unique: its first 8 bytes are the frame's hash.
                part[..8].copy_from_slice(&seed.to_le_bytes());
                stamped = true;
            }
            last = r.end;
        }
        let end = body.len();
        body[last..end].fill(0);

        let mut h = FrameHeader::new(layout);
        h.collector_id = collector_id;
        h.episode_id = episode_id;
        h.step = step;
        h.goal_class = (mix64(frame_seed(collector_id, episode_id, u32::MAX - 1)) % 9) as u32;
        h.action = action(seed);
        h.prev_action = if step == 0 {
            [0.0; 2]
        } else {
            action(frame_seed(collector_id, episode_id, step - 1))
        };
        let mut flags = 0;
        if step == 0 {
            flags |= FrameFlags::EPISODE_START;
        }
        if seed & 0x10 != 0 {
            flags |= FrameFlags::COLLISION;
        }
        // The observed bump: the previous step's collision.
        if step > 0 && frame_seed(collector_id, episode_id, step - 1) & 0x10 != 0 {
            flags |= FrameFlags::BUMPED;
        }
        if step + 1 == len {
            flags |= if episode_id.is_multiple_of(3) {
                FrameFlags::TERMINAL | FrameFlags::SUCCESS
            } else {
                FrameFlags::TRUNCATED
            };
        }
        h.flags = flags;
        h.reward = -0.01
            + if flags & FrameFlags::COLLISION != 0 {
                -0.05
            } else {
                0.0
            };
        h.geodesic = len.saturating_sub(step) as f32 * 0.1;
        h.pose = [
            (seed & 0xFF) as f32 * 0.05,
            ((seed >> 8) & 0xFF) as f32 * 0.05,
            ((seed >> 16) & 0xFF) as f32 * 0.02,
        ];
        h.checksum = frame_checksum(&h, body);
        *header = h;
    }
}

/// A stream of synthetic episodes of one collector.
#[derive(Debug, Clone)]
pub struct SyntheticSource {
    frames: SyntheticFrames,
    collector_id: u32,
    episode_id: u64,
    step: u32,
    len: u32,
    len_range: (u32, u32),
    started: bool,
}

impl SyntheticSource {
    /// Episodes `first_episode, first_episode + 1, …` of `collector_id`, of lengths uniform in
    /// `len_range` (inclusive).
    pub fn new(
        layout: &FrameLayout,
        collector_id: u32,
        first_episode: u64,
        len_range: (u32, u32),
    ) -> Self {
        Self {
            frames: SyntheticFrames::new(layout),
            collector_id,
            episode_id: first_episode,
            step: 0,
            len: episode_len(collector_id, first_episode, len_range.0, len_range.1),
            len_range,
            started: false,
        }
    }

    /// Moves to the next step (the first call moves to step 0 of the first episode).
    pub fn advance(&mut self) {
        if !self.started {
            self.started = true;
        } else if self.step + 1 < self.len {
            self.step += 1;
        } else {
            self.episode_id += 1;
            self.step = 0;
            self.len = episode_len(
                self.collector_id,
                self.episode_id,
                self.len_range.0,
                self.len_range.1,
            );
        }
    }

    /// Current (episode id, step, episode length).
    pub fn position(&self) -> (u64, u32, u32) {
        (self.episode_id, self.step, self.len)
    }

    /// Writes the current frame; calling it again writes the same bytes (a re-send).
    pub fn write(&self, header: &mut FrameHeader, body: &mut [u8]) {
        self.frames.write(
            self.collector_id,
            self.episode_id,
            self.step,
            self.len,
            header,
            body,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::LayoutConfig;
    use crate::validate::validate_frame;

    #[test]
    fn frames_are_valid_deterministic_and_distinct() {
        let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
        let mut src = SyntheticSource::new(&layout, 4, 100, (5, 250));
        let mut storage = vec![0u64; layout.body_bytes() / 8];
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
        let mut h = FrameHeader::new(&layout);
        let mut seen = std::collections::HashSet::new();
        let mut lens = Vec::new();
        for _ in 0..20_000 {
            src.advance();
            src.write(&mut h, body);
            validate_frame(&layout, 4, &h, body).unwrap();
            let again = h.checksum;
            body[5] ^= 1;
            src.write(&mut h, body);
            assert_eq!(h.checksum, again);
            assert!(seen.insert(again), "two frames with the same body");
            let (_, step, len) = src.position();
            if step == 0 {
                lens.push(len);
            }
        }
        assert!(
            lens.iter().any(|&l| l < 20) && lens.iter().any(|&l| l > 100),
            "{lens:?}"
        );
    }
}
