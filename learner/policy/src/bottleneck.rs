//! The bottleneck residual block of ResNet-50, with group normalisation.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

/// Sizes of a [`Bottleneck`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BottleneckConfig {
    /// Input channels.
    pub input: usize,
    /// Channels of the 3×3 convolution; the block puts out 4× as many.
    pub width: usize,
    /// Stride of the 3×3 convolution (and of the projection shortcut).
    pub stride: usize,
}

/// Groups of a group normalisation over `channels`: 8 where they divide evenly, fewer where not.
pub(crate) fn norm_groups(channels: usize) -> usize {
    (1..=8)
        .rev()
        .find(|g| channels.is_multiple_of(*g))
        .unwrap_or(1)
}

/// A group normalisation over `channels`.
pub(crate) fn group_norm(channels: usize, device: &Device) -> GroupNorm {
    GroupNormConfig::new(norm_groups(channels), channels).init(device)
}

impl BottleneckConfig {
    /// Output channels: 4 × `width`.
    pub fn output(&self) -> usize {
        4 * self.width
    }

    /// The block, initialised on `device`; a projection shortcut (1×1 convolution) where the
    /// stride or the channel count changes.
    pub fn init(&self, device: &Device) -> Bottleneck {
        let (i, w, o, s) = (self.input, self.width, self.output(), self.stride);
        let conv = |c_in: usize, c_out: usize, k: usize, stride: usize| {
            Conv2dConfig::new([c_in, c_out], [k, k])
                .with_stride([stride, stride])
                .with_padding(PaddingConfig2d::Explicit(k / 2, k / 2, k / 2, k / 2))
                .with_bias(false)
                .init(device)
        };
        Bottleneck {
            reduce: conv(i, w, 1, 1),
            reduce_norm: group_norm(w, device),
            spatial: conv(w, w, 3, s),
            spatial_norm: group_norm(w, device),
            expand: conv(w, o, 1, 1),
            expand_norm: group_norm(o, device),
            shortcut: (s != 1 || i != o).then(|| Shortcut {
                conv: conv(i, o, 1, s),
                norm: group_norm(o, device),
            }),
        }
    }
}

/// A projection shortcut: 1×1 convolution and normalisation.
#[derive(Module, Debug)]
pub struct Shortcut {
    conv: Conv2d,
    norm: GroupNorm,
}

/// 1×1 reduce, 3×3 (strided), 1×1 expand, each normalised, added to the shortcut, then ReLU.
#[derive(Module, Debug)]
pub struct Bottleneck {
    reduce: Conv2d,
    reduce_norm: GroupNorm,
    spatial: Conv2d,
    spatial_norm: GroupNorm,
    expand: Conv2d,
    expand_norm: GroupNorm,
    shortcut: Option<Shortcut>,
}

impl Bottleneck {
    /// `[N, input, H, W]` → `[N, 4·width, ⌈H/stride⌉, ⌈W/stride⌉]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = relu(self.reduce_norm.forward(self.reduce.forward(x.clone())));
        let y = relu(self.spatial_norm.forward(self.spatial.forward(y)));
        let y = self.expand_norm.forward(self.expand.forward(y));
        let skip = match &self.shortcut {
            Some(s) => s.norm.forward(s.conv.forward(x)),
            None => x,
        };
        relu(y + skip)
    }
}
