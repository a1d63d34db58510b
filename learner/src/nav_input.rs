//! The navigation observations of a batch of crops as tensors: images stacked on channels,
//! LiDAR, previous action, bump bit and goal one-hot, each uploaded once.

use burn::tensor::module::avg_pool2d;
use burn::tensor::ops::AvgPoolOptions;
use burn::tensor::{Device, Tensor, TensorData};
use sacnav_replay::CropBatch;
use sacnav_shared::{FrameFlags, FrameLayout, LIDAR_RAYS, NUM_GOAL_CLASSES};

use crate::encoder::EncoderInput;

/// Which observations the policy sees and how they are scaled (the paper's ablations switch
/// modalities off).
#[derive(Debug, Clone, PartialEq)]
pub struct NavInputConfig {
    /// RGB image.
    pub rgb: bool,
    /// Depth image.
    pub depth: bool,
    /// Goal mask (the paper's "Det").
    pub mask: bool,
    /// LiDAR scan.
    pub lidar: bool,
    /// Images are average-pooled by this factor before the encoder (1: full resolution).
    pub image_scale: usize,
    /// Depth beyond this (metres) reads as this; depth is divided by it.
    pub max_depth: f32,
    /// LiDAR points are divided by this (metres).
    pub lidar_range: f32,
    /// Largest |linear| and |angular| speed: actions are divided by these.
    pub act_scale: [f32; 2],
}

impl Default for NavInputConfig {
    fn default() -> Self {
        Self {
            rgb: true,
            depth: true,
            mask: true,
            lidar: true,
            image_scale: 4,
            max_depth: 10.0,
            lidar_range: 8.0,
            act_scale: [0.5, 1.5],
        }
    }
}

impl NavInputConfig {
    /// Image channels the encoder sees.
    pub fn channels(&self) -> usize {
        3 * usize::from(self.rgb) + usize::from(self.depth) + usize::from(self.mask)
    }
}

/// Why crops cannot become navigation inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavInputError {
    /// The policy wants a modality the frames do not carry.
    #[error("the policy reads {0}, but the frame layout does not carry it")]
    Missing(&'static str),
    /// The image side is not a multiple of the pooling factor.
    #[error("images of {side} pixels cannot be pooled by {scale}")]
    Scale {
        /// Image width or height.
        side: usize,
        /// `image_scale`.
        scale: usize,
    },
}

/// Observations of `B × T` crop steps, row `b·T + t`.
#[derive(Debug, Clone)]
pub struct NavInput {
    /// `[N, C, H/s, W/s]`: RGB/255, depth/max, mask, in that order, those enabled.
    pub images: Option<Tensor<4>>,
    /// `[N, 3, 222]`: agent-relative LiDAR points / range, channels x, y, z.
    pub lidar: Option<Tensor<3>>,
    /// `[N, 2]`: previous action / limits.
    pub prev_action: Tensor<2>,
    /// `[N, 1]`: the previous step collided.
    pub bumped: Tensor<2>,
    /// `[N, 9]`: goal class one-hot.
    pub goal: Tensor<2>,
    /// Crops, `B`.
    pub batch: usize,
    /// Steps per crop, `T`.
    pub crop_len: usize,
}

impl EncoderInput for NavInput {
    fn inner(&self) -> Self {
        Self {
            images: self.images.clone().map(Tensor::inner),
            lidar: self.lidar.clone().map(Tensor::inner),
            prev_action: self.prev_action.clone().inner(),
            bumped: self.bumped.clone().inner(),
            goal: self.goal.clone().inner(),
            batch: self.batch,
            crop_len: self.crop_len,
        }
    }
}

impl NavInput {
    /// The observations of `crops` (frames of `layout`) on `device`.
    pub fn from_crops(
        crops: &CropBatch,
        layout: &FrameLayout,
        config: &NavInputConfig,
        device: &Device,
    ) -> Result<Self, NavInputError> {
        let (b, t) = (crops.batch(), crops.crop_len());
        let n = b * t;
        let (w, h) = layout.image_size();
        let mut channels: Vec<Tensor<4>> = Vec::new();
        if config.rgb {
            if crops.rgb.is_empty() {
                return Err(NavInputError::Missing("rgb"));
            }
            let data = TensorData::new(crops.rgb.clone(), [n, h, w, 3]).convert::<f32>();
            channels.push(
                Tensor::<4>::from_data(data, device)
                    .permute([0, 3, 1, 2])
                    .mul_scalar(1.0 / 255.0),
            );
        }
        if config.depth {
            if crops.depth.is_empty() {
                return Err(NavInputError::Missing("depth"));
            }
            let data = TensorData::new(crops.depth.clone(), [n, 1, h, w]);
            channels.push(
                Tensor::<4>::from_data(data, device)
                    .clamp(0.0, config.max_depth)
                    .mul_scalar(1.0 / config.max_depth),
            );
        }
        if config.mask {
            if crops.mask.is_empty() {
                return Err(NavInputError::Missing("mask"));
            }
            let data = TensorData::new(crops.mask.clone(), [n, 1, h, w]).convert::<f32>();
            channels.push(Tensor::<4>::from_data(data, device));
        }
        let images = if channels.is_empty() {
            None
        } else {
            let s = config.image_scale.max(1);
            for side in [w, h] {
                if side % s != 0 {
                    return Err(NavInputError::Scale { side, scale: s });
                }
            }
            let x = Tensor::cat(channels, 1);
            Some(if s > 1 {
                avg_pool2d(x, AvgPoolOptions::new([s, s]).with_stride([s, s]))
            } else {
                x
            })
        };
        let lidar = if config.lidar {
            if crops.lidar.is_empty() {
                return Err(NavInputError::Missing("lidar"));
            }
            let data = TensorData::new(crops.lidar.clone(), [n, LIDAR_RAYS, 3]);
            Some(
                Tensor::<3>::from_data(data, device)
                    .swap_dims(1, 2)
                    .mul_scalar(1.0 / config.lidar_range),
            )
        } else {
            None
        };
        let classes = NUM_GOAL_CLASSES as usize;
        let mut prev = Vec::with_capacity(n * 2);
        let mut bumped = Vec::with_capacity(n);
        let mut goal = vec![0.0f32; n * classes];
        for (i, hd) in crops.headers.iter().enumerate().take(n) {
            prev.push((hd.prev_action[0] / config.act_scale[0]).clamp(-1.0, 1.0));
            prev.push((hd.prev_action[1] / config.act_scale[1]).clamp(-1.0, 1.0));
            bumped.push(f32::from(u8::from(hd.flags & FrameFlags::BUMPED != 0)));
            if crops.valid[i] == 1 && (hd.goal_class as usize) < classes {
                goal[i * classes + hd.goal_class as usize] = 1.0;
            }
        }
        Ok(Self {
            images,
            lidar,
            prev_action: Tensor::from_data(TensorData::new(prev, [n, 2]), device),
            bumped: Tensor::from_data(TensorData::new(bumped, [n, 1]), device),
            goal: Tensor::from_data(TensorData::new(goal, [n, classes]), device),
            batch: b,
            crop_len: t,
        })
    }
}
