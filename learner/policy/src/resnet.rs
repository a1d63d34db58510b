//! A ResNet-50 trunk with its channel counts scaled down, as the paper's image embedder.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{GroupNorm, Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use crate::bottleneck::{Bottleneck, BottleneckConfig, group_norm};

/// Sizes of a [`ResNet`].
///
/// Normalisation is by groups (8 per layer) rather than by batch: batch statistics would mix
/// the crops of a replay batch and differ between training (many crops) and acting (one step).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResNetConfig {
    /// Input channels.
    pub input: usize,
    /// Channels of the 7×7 stem convolution.
    pub stem: usize,
    /// Width of the bottleneck blocks of each stage (each block puts out 4× its width).
    pub widths: Vec<usize>,
    /// Blocks per stage; every stage after the first halves the resolution.
    pub blocks: Vec<usize>,
    /// Size of the embedding after global average pooling.
    pub output: usize,
}

impl ResNetConfig {
    /// ResNet-50 (stages of 3, 4, 6, 3 bottleneck blocks) with every channel count divided
    /// by `divisor`: by 4 that is a stem of 16 and stage outputs of 64, 128, 256 and 512.
    pub fn resnet50(input: usize, divisor: usize, output: usize) -> Self {
        let d = divisor.max(1);
        Self {
            input,
            stem: (64 / d).max(1),
            widths: [64, 128, 256, 512].map(|w| (w / d).max(1)).to_vec(),
            blocks: vec![3, 4, 6, 3],
            output,
        }
    }

    /// The blocks of every stage in order.
    fn block_configs(&self) -> Vec<BottleneckConfig> {
        let mut input = self.stem;
        let mut blocks = Vec::new();
        for (stage, (&width, &count)) in self.widths.iter().zip(&self.blocks).enumerate() {
            for b in 0..count {
                let stride = if stage > 0 && b == 0 { 2 } else { 1 };
                let block = BottleneckConfig {
                    input,
                    width,
                    stride,
                };
                input = block.output();
                blocks.push(block);
            }
        }
        blocks
    }

    /// The trunk, initialised on `device`.
    pub fn init(&self, device: &Device) -> ResNet {
        let blocks = self.block_configs();
        let features = blocks.last().map_or(self.stem, BottleneckConfig::output);
        ResNet {
            stem: Conv2dConfig::new([self.input, self.stem], [7, 7])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(3, 3, 3, 3))
                .with_bias(false)
                .init(device),
            stem_norm: group_norm(self.stem, device),
            pool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            blocks: blocks.iter().map(|b| b.init(device)).collect(),
            fc: LinearConfig::new(features, self.output).init(device),
        }
    }
}

/// Stem (7×7 convolution, stride 2, and 3×3 max-pooling, stride 2), bottleneck stages, global
/// average pooling and a linear layer.
#[derive(Module, Debug)]
pub struct ResNet {
    stem: Conv2d,
    stem_norm: GroupNorm,
    pool: MaxPool2d,
    blocks: Vec<Bottleneck>,
    fc: Linear,
}

impl ResNet {
    /// `[N, input, H, W]` → `[N, output]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let x = relu(self.stem_norm.forward(self.stem.forward(x)));
        let x = self.pool.forward(x);
        let x = self.blocks.iter().fold(x, |x, b| b.forward(x));
        let [n, c, _, _] = x.dims();
        self.fc.forward(x.mean_dim(3).mean_dim(2).reshape([n, c]))
    }
}
