//! Times the `small` preset's layers one by one on burn's CPU backend, at the shapes of one
//! update (B × T = 640 steps): forward alone, and forward with backward on an autodiff
//! device; each trunk as burn's own layers and as the encoder runs it (the first
//! convolution on unfolded patches, the others as `TapConv`s, the LSTM by
//! `lstm_sequence`). `tests/peer/layer_times.py` times the same layers in PyTorch.
//!
//! ```sh
//! cargo run --release --example layer_times
//! ```

use std::time::Instant;

use burn::nn::conv::{Conv1dConfig, Conv2dConfig};
use burn::nn::{LinearConfig, LstmConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Distribution, Tensor};
use sacnav_policy::{Patches, TapConv, TapConvConfig, lstm_sequence};

const STEPS: usize = 640;
const REPEATS: usize = 10;

/// Median milliseconds of `f` over [`REPEATS`] runs after one untimed run.
fn median_ms(mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[REPEATS / 2]
}

/// Ends a pass: a backward pass from the sum on an autodiff device, a read-back otherwise.
fn finish<const D: usize>(y: Tensor<D>, backward: bool) {
    if backward {
        let _ = y.sum().backward();
    } else {
        let _ = y.into_data();
    }
}

fn random<const D: usize>(shape: [usize; D], device: &Device, grad: bool) -> Tensor<D> {
    let t = Tensor::<D>::random(shape, Distribution::Default, device);
    if grad { t.require_grad() } else { t }
}

/// A [`TapConv`] of `channels` → `out`, kernel `k`, stride `s`, on maps `side` long in
/// `dims` dimensions.
fn tap_conv(
    channels: usize,
    out: usize,
    k: usize,
    s: usize,
    side: usize,
    dims: usize,
    device: &Device,
) -> TapConv {
    TapConvConfig {
        channels,
        out,
        patches: Patches {
            kernel: k,
            stride: s,
        },
        side,
        dims,
    }
    .init(device)
}

/// One row of the table: `(layer, forward ms, forward + backward ms)`.
fn row(name: &str, pass: impl Fn(&Device, bool) -> f64) {
    let device = Device::flex();
    let forward = pass(&device, false);
    let both = pass(&device.clone().autodiff(), true);
    println!("| {name} | {forward:.2} | {both:.2} |");
}

fn main() {
    let n = STEPS;
    println!("| layers ({n} steps) | forward ms | forward + backward ms |");
    println!("|---|---|---|");
    row(
        "image convolutions 5→16 (3/2), 16→32 (3/1), linear 800→128",
        |d, b| {
            let c1 = Conv2dConfig::new([5, 16], [3, 3])
                .with_stride([2, 2])
                .init(d);
            let c2 = Conv2dConfig::new([16, 32], [3, 3]).init(d);
            let fc = LinearConfig::new(800, 128).init(d);
            let x = random([n, 5, 16, 16], d, false);
            median_ms(|| {
                let y = relu(c2.forward(relu(c1.forward(x.clone()))));
                finish(fc.forward(y.reshape([n, 800])), b);
            })
        },
    );
    row(
        "the same, first convolution as a product of patches [31360, 45]",
        |d, b| {
            let p1 = LinearConfig::new(45, 16).init(d);
            let c2 = Conv2dConfig::new([16, 32], [3, 3]).init(d);
            let fc = LinearConfig::new(800, 128).init(d);
            let rows = random([n * 49, 45], d, false);
            median_ms(|| {
                let y = relu(p1.forward(rows.clone())).reshape([n, 7, 7, 16]);
                let y = relu(c2.forward(y.permute([0, 3, 1, 2])));
                finish(fc.forward(y.reshape([n, 800])), b);
            })
        },
    );
    row(
        "LiDAR convolutions 3→8 (5/3), 8→16 (3/2), 16→16 (3/2), linear 272→128",
        |d, b| {
            let c1 = Conv1dConfig::new(3, 8, 5).with_stride(3).init(d);
            let c2 = Conv1dConfig::new(8, 16, 3).with_stride(2).init(d);
            let c3 = Conv1dConfig::new(16, 16, 3).with_stride(2).init(d);
            let fc = LinearConfig::new(272, 128).init(d);
            let x = random([n, 3, 222], d, false);
            median_ms(|| {
                let y = relu(c3.forward(relu(c2.forward(relu(c1.forward(x.clone()))))));
                finish(fc.forward(y.reshape([n, 272])), b);
            })
        },
    );
    row(
        "the same, first convolution as a product of patches [46720, 15]",
        |d, b| {
            let p1 = LinearConfig::new(15, 8).init(d);
            let c2 = Conv1dConfig::new(8, 16, 3).with_stride(2).init(d);
            let c3 = Conv1dConfig::new(16, 16, 3).with_stride(2).init(d);
            let fc = LinearConfig::new(272, 128).init(d);
            let rows = random([n * 73, 15], d, false);
            median_ms(|| {
                let y = relu(p1.forward(rows.clone()))
                    .reshape([n, 73, 8])
                    .swap_dims(1, 2);
                let y = relu(c3.forward(relu(c2.forward(y))));
                finish(fc.forward(y.reshape([n, 272])), b);
            })
        },
    );
    row(
        "the same, second convolution a TapConv (channels last)",
        |d, b| {
            let p1 = LinearConfig::new(45, 16).init(d);
            let c2 = tap_conv(16, 32, 3, 1, 7, 2, d);
            let fc = LinearConfig::new(800, 128).init(d);
            let rows = random([n * 49, 45], d, false);
            median_ms(|| {
                let y = relu(p1.forward(rows.clone())).reshape([n, 49, 16]);
                let y = relu(c2.forward(y));
                finish(fc.forward(y.reshape([n, 800])), b);
            })
        },
    );
    row(
        "the same, later convolutions TapConvs (channels last)",
        |d, b| {
            let p1 = LinearConfig::new(15, 8).init(d);
            let c2 = tap_conv(8, 16, 3, 2, 73, 1, d);
            let c3 = tap_conv(16, 16, 3, 2, 36, 1, d);
            let fc = LinearConfig::new(272, 128).init(d);
            let rows = random([n * 73, 15], d, false);
            median_ms(|| {
                let y = relu(p1.forward(rows.clone())).reshape([n, 73, 8]);
                let y = relu(c3.forward(relu(c2.forward(y))));
                finish(fc.forward(y.reshape([n, 272])), b);
            })
        },
    );
    row("one embedding MLP 9→128→128", |d, b| {
        let (l1, l2) = (
            LinearConfig::new(9, 128).init(d),
            LinearConfig::new(128, 128).init(d),
        );
        let x = random([n, 9], d, false);
        median_ms(|| finish(l2.forward(relu(l1.forward(x.clone()))), b))
    });
    row("LSTM 128→128 over 32 crops of 20 steps", |d, b| {
        let lstm = LstmConfig::new(128, 128, true).init(d);
        let x = random([32, 20, 128], d, b);
        median_ms(|| finish(lstm.forward(x.clone(), None).0, b))
    });
    row("the same through lstm_sequence", |d, b| {
        let lstm = LstmConfig::new(128, 128, true).init(d);
        let x = random([32, 20, 128], d, b);
        median_ms(|| finish(lstm_sequence(&lstm, x.clone(), None).0, b))
    });
    row("one critic head 130→128→1", |d, b| {
        let (l1, l2) = (
            LinearConfig::new(130, 128).init(d),
            LinearConfig::new(128, 1).init(d),
        );
        let x = random([n, 130], d, b);
        median_ms(|| finish(l2.forward(relu(l1.forward(x.clone()))), b))
    });
}
