//! A multi-layer perceptron: linear layers with ReLU between them.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use crate::seeded_init::reseed;

/// Sizes of an [`Mlp`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MlpConfig {
    /// Input features.
    pub input: usize,
    /// Widths of the hidden layers (default two of 256).
    pub hidden: Vec<usize>,
    /// Output features.
    pub output: usize,
}

impl MlpConfig {
    /// `input` → 256 → 256 → `output`.
    pub fn new(input: usize, output: usize) -> Self {
        Self {
            input,
            hidden: vec![256, 256],
            output,
        }
    }

    /// The same with hidden layers of `widths`.
    pub fn with_hidden(mut self, widths: &[usize]) -> Self {
        self.hidden = widths.to_vec();
        self
    }

    /// Input, hidden and output widths in order.
    fn sizes(&self) -> Vec<usize> {
        let mut sizes = vec![self.input];
        sizes.extend(&self.hidden);
        sizes.push(self.output);
        sizes
    }

    /// The layers, initialised on `device`.
    pub fn init(&self, device: &Device) -> Mlp {
        Mlp {
            layers: self
                .sizes()
                .windows(2)
                .map(|w| LinearConfig::new(w[0], w[1]).init(device))
                .collect(),
        }
    }

    /// The layers, initialised on `device` from `seed` alone (uniform in ±1/√fan-in, weights
    /// and biases), so the same seed gives the same network whatever else uses the device's
    /// generator.
    pub fn init_seeded(&self, device: &Device, seed: u64) -> Mlp {
        reseed(self.init(device), seed)
    }
}

/// Linear layers with ReLU after every one but the last.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// `[N, input]` → `[N, output]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        self.layers.iter().enumerate().fold(x, |x, (i, layer)| {
            let y = layer.forward(x);
            if i < last { relu(y) } else { y }
        })
    }
}
