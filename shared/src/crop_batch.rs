//! Caller-owned batch buffers that crops of frames are copied into (by the replay store's
//! sampler, or by a collector's policy from its current frames), one contiguous buffer per
//! modality.

use crate::header::FrameHeader;
use crate::layout::{FrameLayout, LIDAR_RAYS, Modality};

/// Where one crop of a batch came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CropInfo {
    /// Sequence number of the unroll.
    pub seq: u64,
    /// Collector id.
    pub collector_id: u32,
    /// Episode id.
    pub episode_id: u64,
    /// Step index of the crop's first frame.
    pub first_step: u32,
    /// Valid steps (the rest is padding).
    pub len: u32,
    /// The unroll's flags in the replay store (`sacnav_store::format::UnrollFlags`).
    pub unroll_flags: u32,
    /// Whether the crop ends where its unroll ends.
    pub ends_unroll: bool,
}

/// A batch of `B` crops of `T` steps, each modality one contiguous row-major buffer of shape
/// `B × T × …`, ready to become a tensor without conversion:
///
/// - `headers`: `B × T` [`FrameHeader`]s (actions, rewards, flags, poses)
/// - `rgb`: `B × T × H × W × 3` u8
/// - `depth`: `B × T × H × W` f32
/// - `mask`: `B × T × H × W` u8
/// - `lidar`: `B × T × 222 × 3` f32
/// - `state`: `B × T × S` f32 (`S` = `layout.state`)
/// - `valid`: `B × T` u8, 1 for real steps and 0 for padding
///
/// Buffers of modalities the layout lacks are empty.
#[derive(Debug, Clone)]
pub struct CropBatch {
    layout_hash: u64,
    batch: usize,
    crop_len: usize,
    /// Frame headers.
    pub headers: Vec<FrameHeader>,
    /// RGB images.
    pub rgb: Vec<u8>,
    /// Depth images.
    pub depth: Vec<f32>,
    /// Goal masks.
    pub mask: Vec<u8>,
    /// LiDAR scans.
    pub lidar: Vec<f32>,
    /// State vectors.
    pub state: Vec<f32>,
    /// Validity mask.
    pub valid: Vec<u8>,
    /// Per-crop provenance.
    pub crops: Vec<CropInfo>,
}

impl CropBatch {
    /// Buffers for `batch` crops of `crop_len` steps of `layout`.
    pub fn new(layout: &FrameLayout, batch: usize, crop_len: usize) -> Self {
        let n = batch * crop_len;
        let (w, h) = layout.image_size();
        let len = |m: Modality, per: usize| {
            if layout.range(m).is_some() {
                n * per
            } else {
                0
            }
        };
        Self {
            layout_hash: layout.hash(),
            batch,
            crop_len,
            headers: vec![bytemuck::Zeroable::zeroed(); n],
            rgb: vec![0; len(Modality::Rgb, w * h * 3)],
            depth: vec![0.0; len(Modality::Depth, w * h)],
            mask: vec![0; len(Modality::Mask, w * h)],
            lidar: vec![0.0; len(Modality::Lidar, LIDAR_RAYS * 3)],
            state: vec![0.0; len(Modality::State, layout.state_len())],
            valid: vec![0; n],
            crops: vec![CropInfo::default(); batch],
        }
    }

    /// Crops per batch, B.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Steps per crop, T.
    pub fn crop_len(&self) -> usize {
        self.crop_len
    }

    /// Layout hash the buffers were shaped for.
    pub fn layout_hash(&self) -> u64 {
        self.layout_hash
    }

    /// Bytes one step occupies across all buffers (header and modalities).
    pub fn bytes_per_step(&self) -> usize {
        let n = self.headers.len().max(1);
        (self.headers.len() * FrameHeader::SIZE
            + self.rgb.len()
            + self.depth.len() * 4
            + self.mask.len()
            + self.lidar.len() * 4
            + self.state.len() * 4)
            / n
    }

    /// Rebuilds the body of step `t` of crop `b` as it was stored (modalities at their layout
    /// offsets, zero padding), e.g. to recompute its checksum.
    pub fn body_of(&self, layout: &FrameLayout, b: usize, t: usize) -> Vec<u8> {
        let i = b * self.crop_len + t;
        let mut body = vec![0u8; layout.body_bytes()];
        let parts: [(Modality, &[u8]); 5] = [
            (Modality::Rgb, &self.rgb),
            (Modality::Depth, bytemuck::cast_slice(&self.depth)),
            (Modality::Mask, &self.mask),
            (Modality::Lidar, bytemuck::cast_slice(&self.lidar)),
            (Modality::State, bytemuck::cast_slice(&self.state)),
        ];
        for (m, buf) in parts {
            if let Some(r) = layout.range(m) {
                body[r.clone()].copy_from_slice(&buf[i * r.len()..(i + 1) * r.len()]);
            }
        }
        body
    }
}
