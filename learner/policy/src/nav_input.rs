//! The navigation observations of a batch of crops (or of a collector's lanes) as tensors:
//! images stacked on channels, LiDAR, previous action, bump bit and goal one-hot, each read in
//! place and uploaded once.

use burn::tensor::{Device, Tensor, TensorData};
use sacnav_shared::CropBatch;
use sacnav_shared::{ActionBound, FrameFlags, FrameLayout, LIDAR_RAYS, Modality, NUM_GOAL_CLASSES};

use crate::encoder::EncoderInput;
use crate::observed_steps::ObservedSteps;
use crate::patches::Patches;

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
    /// Ranges of the linear and angular speed: the policy's [−1, 1]² maps onto them, and
    /// previous actions are mapped back into [−1, 1]² by them.
    pub actions: [ActionBound; 2],
    /// Unfold the pooled images into the patches of the first convolution (the input is
    /// then [`NavInput::image_patches`], not [`NavInput::images`]).
    pub image_patches: Option<Patches>,
    /// Unfold the LiDAR scans into the patches of the first 1-D convolution (the input is
    /// then [`NavInput::lidar_patches`], not [`NavInput::lidar`]).
    pub lidar_patches: Option<Patches>,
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
            actions: [ActionBound::new(-0.1, 0.5), ActionBound::symmetric(1.5)],
            image_patches: None,
            lidar_patches: None,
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
    /// The steps are not `batch × crop_len` of them.
    #[error("{steps} observed steps are not {batch} crops of {crop_len}")]
    Steps {
        /// Steps given.
        steps: usize,
        /// Crops asked for.
        batch: usize,
        /// Steps per crop asked for.
        crop_len: usize,
    },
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
    /// The first convolution's kernel does not fit the input.
    #[error("patches of {kernel} do not fit an input of {len}")]
    Patches {
        /// Pooled image side or LiDAR rays.
        len: usize,
        /// Kernel side.
        kernel: usize,
    },
}

/// Observations of `B × T` crop steps, row `b·T + t`.
#[derive(Debug, Clone)]
pub struct NavInput {
    /// `[N, C, H/s, W/s]`: RGB/255, depth/max, mask, in that order, those enabled.
    pub images: Option<Tensor<4>>,
    /// `[N·P², C·k²]`: the same images unfolded into the patches of the first convolution
    /// ([`NavInputConfig::image_patches`]), rows (step, patch row, patch column).
    pub image_patches: Option<Tensor<2>>,
    /// `[N, 3, 222]`: agent-relative LiDAR points / range, channels x, y, z.
    pub lidar: Option<Tensor<3>>,
    /// `[N·P, 3·k]`: the same scans unfolded into the patches of the first 1-D convolution
    /// ([`NavInputConfig::lidar_patches`]), rows (step, position).
    pub lidar_patches: Option<Tensor<2>>,
    /// `[N, 2]`: previous action, mapped into [−1, 1] by the action ranges.
    pub prev_action: Tensor<2>,
    /// `[N, 1]`: the previous step collided.
    pub bumped: Tensor<2>,
    /// `[N, 9]`: goal class one-hot.
    pub goal: Tensor<2>,
    /// Crops, `B`.
    pub batch: usize,
    /// Steps per crop, `T`.
    pub crop_len: usize,
    /// The first steps of each crop that only warm up the LSTM state (see
    /// [`NavInput::with_burn_in`]).
    pub burn_in: usize,
}

impl EncoderInput for NavInput {
    fn inner(&self) -> Self {
        Self {
            images: self.images.clone().map(Tensor::inner),
            image_patches: self.image_patches.clone().map(Tensor::inner),
            lidar: self.lidar.clone().map(Tensor::inner),
            lidar_patches: self.lidar_patches.clone().map(Tensor::inner),
            prev_action: self.prev_action.clone().inner(),
            bumped: self.bumped.clone().inner(),
            goal: self.goal.clone().inner(),
            batch: self.batch,
            crop_len: self.crop_len,
            burn_in: self.burn_in,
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
        let shape = (crops.batch(), crops.crop_len());
        Self::from_steps(crops, shape, layout, config, device)
    }

    /// The observations of `steps`, read in place, as `batch` crops of `crop_len` steps (row
    /// `b·T + t`; frames of `layout`) on `device`: the lanes of a collector are `lanes` crops
    /// of one step.
    pub fn from_steps(
        steps: &impl ObservedSteps,
        (b, t): (usize, usize),
        layout: &FrameLayout,
        config: &NavInputConfig,
        device: &Device,
    ) -> Result<Self, NavInputError> {
        let n = b * t;
        if steps.steps() != n {
            return Err(NavInputError::Steps {
                steps: steps.steps(),
                batch: b,
                crop_len: t,
            });
        }
        let (w, h) = layout.image_size();
        for (wanted, modality, name) in [
            (config.rgb, Modality::Rgb, "rgb"),
            (config.depth, Modality::Depth, "depth"),
            (config.mask, Modality::Mask, "mask"),
            (config.lidar, Modality::Lidar, "lidar"),
        ] {
            if wanted && !steps.carries(modality) {
                return Err(NavInputError::Missing(name));
            }
        }
        let c = config.channels();
        let (images, image_patches) = if c == 0 {
            (None, None)
        } else {
            let s = config.image_scale.max(1);
            for side in [w, h] {
                if side % s != 0 {
                    return Err(NavInputError::Scale { side, scale: s });
                }
            }
            let (oh, ow) = (h / s, w / s);
            let pooled = pool_images(steps, config, n, (w, h), s);
            match config.image_patches {
                Some(p) => {
                    let side = p.out_len(oh);
                    if oh != ow || side == 0 {
                        return Err(NavInputError::Patches {
                            len: oh.min(ow),
                            kernel: p.kernel,
                        });
                    }
                    let rows = p.unfold_2d(&pooled, n, c, oh);
                    let rows = TensorData::new(rows, [n * side * side, p.width_2d(c)]);
                    (None, Some(Tensor::<2>::from_data(rows, device)))
                }
                None => {
                    let pixels = TensorData::new(pooled, [n, c, oh, ow]);
                    (Some(Tensor::<4>::from_data(pixels, device)), None)
                }
            }
        };
        let lidar_patches = match (config.lidar, config.lidar_patches) {
            (true, Some(p)) => {
                let len = p.out_len(LIDAR_RAYS);
                if len == 0 {
                    return Err(NavInputError::Patches {
                        len: LIDAR_RAYS,
                        kernel: p.kernel,
                    });
                }
                let scan = |i| steps.lidar(i);
                let rows = p.unfold_1d_each(scan, n, LIDAR_RAYS, 3, 1.0 / config.lidar_range);
                Some(Tensor::<2>::from_data(
                    TensorData::new(rows, [n * len, p.width_1d(3)]),
                    device,
                ))
            }
            _ => None,
        };
        let lidar = (config.lidar && config.lidar_patches.is_none()).then(|| {
            // [N, 222, 3] points → [N, 3, 222] channels, scaled.
            let inv = 1.0 / config.lidar_range;
            let mut v = vec![0.0f32; n * 3 * LIDAR_RAYS];
            for (i, out) in v.chunks_exact_mut(3 * LIDAR_RAYS).enumerate() {
                let scan = steps.lidar(i);
                for (r, p) in scan.chunks_exact(3).enumerate() {
                    for k in 0..3 {
                        out[k * LIDAR_RAYS + r] = p[k] * inv;
                    }
                }
            }
            Tensor::<3>::from_data(TensorData::new(v, [n, 3, LIDAR_RAYS]), device)
        });
        let classes = NUM_GOAL_CLASSES as usize;
        let mut prev = Vec::with_capacity(n * 2);
        let mut bumped = Vec::with_capacity(n);
        let mut goal = vec![0.0f32; n * classes];
        for i in 0..n {
            let hd = steps.header(i);
            prev.push(config.actions[0].normalize(hd.prev_action[0]));
            prev.push(config.actions[1].normalize(hd.prev_action[1]));
            bumped.push(f32::from(u8::from(hd.flags & FrameFlags::BUMPED != 0)));
            if steps.is_valid(i) && (hd.goal_class as usize) < classes {
                goal[i * classes + hd.goal_class as usize] = 1.0;
            }
        }
        Ok(Self {
            images,
            image_patches,
            lidar,
            lidar_patches,
            prev_action: Tensor::from_data(TensorData::new(prev, [n, 2]), device),
            bumped: Tensor::from_data(TensorData::new(bumped, [n, 1]), device),
            goal: Tensor::from_data(TensorData::new(goal, [n, classes]), device),
            batch: b,
            crop_len: t,
            burn_in: 0,
        })
    }

    /// The same, the first `steps` of each crop (fewer than `T`) only warming up the encoder's
    /// recurrent state: no gradient reaches or leaves them.
    pub fn with_burn_in(mut self, steps: usize) -> Self {
        self.burn_in = steps.min(self.crop_len.saturating_sub(1));
        self
    }
}

/// The enabled images of `n` crop steps, each averaged over `s × s` blocks, as `[N, C, H/s,
/// W/s]` f32 channels: RGB / 255, depth clamped to `max_depth` / `max_depth`, mask. One pass
/// over the bytes, split across the cores.
fn pool_images(
    steps: &impl ObservedSteps,
    config: &NavInputConfig,
    n: usize,
    (w, h): (usize, usize),
    s: usize,
) -> Vec<f32> {
    let c = config.channels();
    let (oh, ow) = (h / s, w / s);
    let per_image = c * oh * ow;
    let mut out = vec![0.0f32; n * per_image];
    let inv = 1.0 / (s * s) as f32;
    let pool_one = |i: usize, dst: &mut [f32]| {
        let mut plane = 0;
        let pool = |dst: &mut [f32], read: &dyn Fn(usize) -> f32| {
            for oy in 0..oh {
                for ox in 0..ow {
                    let mut sum = 0.0;
                    for dy in 0..s {
                        let row = (oy * s + dy) * w + ox * s;
                        for dx in 0..s {
                            sum += read(row + dx);
                        }
                    }
                    dst[oy * ow + ox] = sum * inv;
                }
            }
        };
        if config.rgb {
            let rgb = steps.rgb(i);
            for k in 0..3 {
                let d = &mut dst[plane * oh * ow..(plane + 1) * oh * ow];
                pool(d, &|p| f32::from(rgb[p * 3 + k]) * (1.0 / 255.0));
                plane += 1;
            }
        }
        if config.depth {
            let depth = steps.depth(i);
            let (max, inv_max) = (config.max_depth, 1.0 / config.max_depth);
            let d = &mut dst[plane * oh * ow..(plane + 1) * oh * ow];
            pool(d, &|p| depth[p].clamp(0.0, max) * inv_max);
            plane += 1;
        }
        if config.mask {
            let mask = steps.mask(i);
            let d = &mut dst[plane * oh * ow..(plane + 1) * oh * ow];
            pool(d, &|p| f32::from(mask[p]));
        }
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(n.max(1));
    let per_thread = n.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        for (chunk_index, chunk) in out.chunks_mut(per_thread * per_image).enumerate() {
            let pool_one = &pool_one;
            scope.spawn(move || {
                for (k, dst) in chunk.chunks_mut(per_image).enumerate() {
                    pool_one(chunk_index * per_thread + k, dst);
                }
            });
        }
    });
    out
}
