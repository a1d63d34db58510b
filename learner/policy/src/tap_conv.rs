//! A convolution without padding over a channels-last map, as one matrix product of the
//! gathered taps ([`TapIndex`]) by its weights.

use std::sync::Arc;

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::patches::Patches;
use crate::tap_index::TapIndex;
use crate::tap_product::tap_product;

/// Sizes of a [`TapConv`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TapConvConfig {
    /// Input channels.
    pub channels: usize,
    /// Output channels.
    pub out: usize,
    /// Kernel and stride.
    pub patches: Patches,
    /// Input positions along a side.
    pub side: usize,
    /// 1 (a line) or 2 (a square map).
    pub dims: usize,
}

impl TapConvConfig {
    /// Output positions along a side.
    pub fn out_side(&self) -> usize {
        self.patches.out_len(self.side)
    }

    /// The layer, its weights drawn by burn's generator as a linear layer of `taps · channels`
    /// inputs (a convolution's fan-in).
    pub fn init(&self, device: &Device) -> TapConv {
        let taps = self.patches.kernel.pow(self.dims.clamp(1, 2) as u32);
        TapConv {
            linear: LinearConfig::new(taps * self.channels, self.out).init(device),
            kernel: self.patches.kernel,
            stride: self.patches.stride,
            side: self.side,
            dims: self.dims.clamp(1, 2),
        }
    }
}

/// A convolution without padding on channels-last maps: its weights a linear layer
/// `[taps · channels, out]`, rows ordered (tap, channel) with taps in kernel order (row by row
/// in 2-D); the same function as a convolution whose weight `[out, channels, k…]` holds them.
#[derive(Module, Debug)]
pub struct TapConv {
    linear: Linear,
    kernel: usize,
    stride: usize,
    side: usize,
    dims: usize,
}

impl TapConv {
    /// The table of taps for this layer's input size.
    pub fn index(&self) -> TapIndex {
        let patches = Patches {
            kernel: self.kernel,
            stride: self.stride,
        };
        if self.dims == 2 {
            TapIndex::conv_2d(patches, self.side)
        } else {
            TapIndex::conv_1d(patches, self.side)
        }
    }

    /// `[N, side^dims, C]` → `[N, out^dims, out channels]`, no activation. On burn's CPU
    /// backend one operation of its own ([`tap_product`]); elsewhere the gather and a linear
    /// layer.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let index = Arc::new(self.index());
        if let Some(bias) = &self.linear.bias {
            let fast = tap_product(&x, &self.linear.weight.val(), &bias.val(), &index);
            if let Some(y) = fast {
                return y;
            }
        }
        self.composed(x, &index)
    }

    /// The same from burn's operations: the taps gathered by `select`, then the linear
    /// layer.
    fn composed(&self, x: Tensor<3>, index: &TapIndex) -> Tensor<3> {
        let [n, _, c] = x.dims();
        let rows: Vec<i64> = index.rows().iter().map(|&r| i64::from(r)).collect();
        let len = rows.len();
        let rows = Tensor::<1, Int>::from_data(TensorData::new(rows, [len]), &x.device());
        let (p, width) = (index.positions(), index.taps() * c);
        let taps = x.select(1, rows).reshape([n * p, width]);
        let y = self.linear.forward(taps);
        let [_, out] = y.dims();
        y.reshape([n, p, out])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::nn::conv::{Conv1dConfig, Conv2dConfig};
    use burn::tensor::{Distribution, Tolerance};

    /// `conv`'s weight `[out, c, k…]` as a tap layer's `[taps · c, out]`.
    fn tap_weight(conv_weight: Tensor<2>, c: usize, taps: usize) -> Tensor<2> {
        // [out, c · taps] (c major) → [out, c, taps] → [out, taps, c] → [taps · c, out].
        let [out, _] = conv_weight.dims();
        conv_weight
            .reshape([out, c, taps])
            .swap_dims(1, 2)
            .reshape([out, taps * c])
            .transpose()
    }

    #[test]
    fn a_2d_tap_layer_is_burns_conv2d() {
        let device = Device::flex();
        let (n, c, out, side) = (3, 4, 6, 7);
        let config = TapConvConfig {
            channels: c,
            out,
            patches: Patches {
                kernel: 3,
                stride: 1,
            },
            side,
            dims: 2,
        };
        let conv = Conv2dConfig::new([c, out], [3, 3]).init(&device);
        let mut layer = config.init(&device);
        let weight = tap_weight(conv.weight.val().reshape([out, c * 9]), c, 9);
        layer.linear.weight = Param::from_tensor(weight);
        layer.linear.bias = conv.bias.clone();
        let x = Tensor::<4>::random([n, c, side, side], Distribution::Default, &device);
        let expected = conv.forward(x.clone()); // [n, out, 5, 5]
        let ours = layer.forward(x.permute([0, 2, 3, 1]).reshape([n, side * side, c]));
        let p = config.out_side();
        let ours = ours.reshape([n, p, p, out]).permute([0, 3, 1, 2]);
        ours.into_data()
            .assert_approx_eq::<f32>(&expected.into_data(), Tolerance::absolute(1e-5));
    }

    #[test]
    fn a_1d_tap_layer_is_burns_conv1d() {
        let device = Device::flex();
        let (n, c, out, len) = (2, 8, 16, 73);
        let config = TapConvConfig {
            channels: c,
            out,
            patches: Patches {
                kernel: 3,
                stride: 2,
            },
            side: len,
            dims: 1,
        };
        let conv = Conv1dConfig::new(c, out, 3).with_stride(2).init(&device);
        let mut layer = config.init(&device);
        let weight = tap_weight(conv.weight.val().reshape([out, c * 3]), c, 3);
        layer.linear.weight = Param::from_tensor(weight);
        layer.linear.bias = conv.bias.clone();
        let x = Tensor::<3>::random([n, c, len], Distribution::Default, &device);
        let expected = conv.forward(x.clone()); // [n, out, 36]
        let ours = layer.forward(x.swap_dims(1, 2)).swap_dims(1, 2);
        assert_eq!(ours.dims(), [n, out, config.out_side()]);
        ours.into_data()
            .assert_approx_eq::<f32>(&expected.into_data(), Tolerance::absolute(1e-5));
    }

    #[test]
    fn the_cpu_kernel_and_its_gradients_are_the_composed_layers() {
        let device = Device::flex().autodiff();
        let config = TapConvConfig {
            channels: 3,
            out: 5,
            patches: Patches {
                kernel: 3,
                stride: 1,
            },
            side: 6,
            dims: 2,
        };
        let layer = config.init(&device);
        let index = Arc::new(layer.index());
        let x = Tensor::<3>::random([4, 36, 3], Distribution::Default, &device).require_grad();
        let w = Tensor::<3>::random([4, 16, 5], Distribution::Default, &device);
        let bias = layer.linear.bias.as_ref().unwrap().val();
        let weight = layer.linear.weight.val();
        let fast = tap_product(&x, &weight, &bias, &index).expect("the CPU path");
        let composed = layer.composed(x.clone(), &index);
        let close = |a: Tensor<3>, b: Tensor<3>| {
            a.into_data()
                .assert_approx_eq::<f32>(&b.into_data(), Tolerance::absolute(1e-5))
        };
        close(fast.clone(), composed.clone());
        let g1 = (fast * w.clone()).sum().backward();
        let g2 = (composed * w).sum().backward();
        close(x.grad(&g1).unwrap(), x.grad(&g2).unwrap());
        weight
            .grad(&g1)
            .unwrap()
            .into_data()
            .assert_approx_eq::<f32>(
                &weight.grad(&g2).unwrap().into_data(),
                Tolerance::absolute(1e-5),
            );
        bias.grad(&g1).unwrap().into_data().assert_approx_eq::<f32>(
            &bias.grad(&g2).unwrap().into_data(),
            Tolerance::absolute(1e-5),
        );
    }
}
