//! A single-layer LSTM over whole sequences with its own forward and backward passes on
//! burn's CPU backend.
//!
//! burn's `Lstm` runs each step as some twenty tensor operations (eight matrix products,
//! the gates, the cell), each recorded by autodiff and each of a few microseconds of work
//! behind tens of microseconds of overhead. Here the input products of every step are one
//! matrix product in the graph, and the recurrence is one operation: per step one product
//! by the hidden weights and the gates computed in place, forward; per step one product by
//! their transpose and one product in all for the hidden weights' gradient, backward. The
//! parameters stay those of burn's `Lstm` (its records load as before); on another backend,
//! or for an `Lstm` configured otherwise than the encoder's (coupled gates, clipping, other
//! activations, reversed), its own forward runs.

use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Flex};
use burn::nn::activation::Activation;
use burn::nn::{GateController, Lstm, LstmState};
use burn::tensor::{Tensor, TensorData};

use crate::flex_path::{FlexPath, flex, transposed, values};

/// `x` `[B, T, D]` through `lstm` from `state` (`None`: zero): the hidden state of every
/// step `[B, T, H]` and the state after the last, as `Lstm::forward` gives them.
pub fn lstm_sequence(
    lstm: &Lstm,
    x: Tensor<3>,
    state: Option<LstmState<2>>,
) -> (Tensor<3>, LstmState<2>) {
    let steps = x.dims()[1];
    let Some(path) = FlexPath::of(&x).filter(|_| is_plain(lstm) && steps > 0) else {
        return lstm.forward(x, state);
    };
    let [b, t, d] = x.dims();
    let h = lstm.d_hidden;
    let gates = gates(lstm);
    let (wx, wh, bias) = (
        Tensor::cat(
            gates
                .iter()
                .map(|g| g.input_transform.weight.val())
                .collect(),
            1,
        ),
        Tensor::cat(
            gates
                .iter()
                .map(|g| g.hidden_transform.weight.val())
                .collect(),
            1,
        ),
        Tensor::cat(
            gates
                .iter()
                .map(|g| {
                    let bias = |l: &burn::nn::Linear| l.bias.as_ref().map(|p| p.val());
                    match (bias(&g.input_transform), bias(&g.hidden_transform)) {
                        (Some(a), Some(b)) => a + b,
                        (Some(a), None) | (None, Some(a)) => a,
                        (None, None) => Tensor::zeros([h], &x.device()),
                    }
                })
                .collect(),
            0,
        ),
    );
    let device = x.device();
    // burn's own forward, should a tensor not come apart as checked above.
    let fallback = (x.clone(), state.clone());
    let xp = (x.reshape([b * t, d]).matmul(wx) + bias.unsqueeze_dim(0)).reshape([b, t, 4 * h]);
    let (c0, h0) = match state {
        Some(s) => (s.cell, s.hidden),
        None => (
            Tensor::zeros([b, h], &device),
            Tensor::zeros([b, h], &device),
        ),
    };
    let dims = Dims { b, t, h };
    let out = match path {
        FlexPath::Plain => {
            let prim = |x: Tensor<2>| x.try_into_primitive::<Flex>().ok();
            let xp = xp.try_into_primitive::<Flex>().ok();
            match (xp, prim(wh), prim(h0), prim(c0)) {
                (Some(xp), Some(wh), Some(h0), Some(c0)) => {
                    let trace = Trace::run(&values(&xp), &wh, &values(&h0), &values(&c0), dims);
                    Some(Tensor::from_primitive::<Flex>(trace.output()))
                }
                _ => None,
            }
        }
        FlexPath::Tracked => {
            let prim = |x: Tensor<2>| x.try_into_primitive::<Autodiff<Flex>>().ok();
            let xp = xp.try_into_primitive::<Autodiff<Flex>>().ok();
            match (xp, prim(wh), prim(h0), prim(c0)) {
                (Some(xp), Some(wh), Some(h0), Some(c0)) => {
                    Some(Tensor::from_primitive::<Autodiff<Flex>>(tracked(
                        xp, wh, h0, c0, dims,
                    )))
                }
                _ => None,
            }
        }
    };
    let Some(out) = out else {
        return lstm.forward(fallback.0, fallback.1);
    };
    drop(fallback);
    let hidden = out.clone().narrow(2, 0, h);
    let last = out.narrow(1, t - 1, 1).reshape([b, 2 * h]);
    let state = LstmState::new(last.clone().narrow(1, h, h), last.narrow(1, 0, h));
    (hidden, state)
}

/// The encoder's LSTM: separate gates, sigmoid gates, tanh cell and output, no clipping, in
/// time order, batch first.
fn is_plain(lstm: &Lstm) -> bool {
    !lstm.input_forget
        && lstm.forget_gate.is_some()
        && lstm.clip.is_none()
        && !lstm.reverse
        && lstm.batch_first
        && matches!(lstm.gate_activation, Activation::Sigmoid(_))
        && matches!(lstm.cell_activation, Activation::Tanh(_))
        && matches!(lstm.hidden_activation, Activation::Tanh(_))
}

/// The gates in this kernel's order: input, forget, cell, output.
fn gates(lstm: &Lstm) -> Vec<&GateController> {
    let mut gates = vec![&lstm.input_gate];
    gates.extend(lstm.forget_gate.as_ref());
    gates.extend([&lstm.cell_gate, &lstm.output_gate]);
    gates
}

/// Batch, steps, hidden size.
#[derive(Debug, Clone, Copy)]
struct Dims {
    b: usize,
    t: usize,
    h: usize,
}

/// `eˣ` to within a few units in the last place, without branches or library calls, so
/// that loops over it vectorise: `2ⁿ · e^r` with `n = round(x / ln 2)` and `e^r` a degree-6
/// polynomial on `|r| ≤ ln 2 / 2`.
fn exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // Adding and removing 1.5 · 2²³ rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let n = (x * LOG2E + ROUND) - ROUND;
    let r = x - n * LN2_HI - n * LN2_LO;
    let p = 1.987_569_1e-4_f32;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 1.666_666_5e-1;
    let p = p * r + 0.5;
    let e = p * r * r + r + 1.0;
    // n is in [−126, 127]: 2ⁿ is a normal float.
    e * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

fn tanh(x: f32) -> f32 {
    2.0 * sigmoid(2.0 * x) - 1.0
}

/// Rows of [`step_product`] computed together: each row of `b` is read once for all of them.
const ROW_BLOCK: usize = 4;

/// `a` `[m, k]` times `b` `[k, n]` (both row-major), for the recurrence's small products
/// (`m` the batch, `b` the same weights every step): blocks of rows on the thread pool,
/// each block one pass over `b`. The general product packs `b` again on every call, which
/// for these sizes costs more than the arithmetic.
fn step_product(a: &[f32], m: usize, k: usize, b: &[f32], n: usize) -> Vec<f32> {
    use rayon::prelude::*;
    let mut out = vec![0.0f32; m * n];
    if n == 0 {
        return out;
    }
    out.par_chunks_mut(ROW_BLOCK * n)
        .zip(a.par_chunks(ROW_BLOCK * k))
        .for_each(|(out, a)| {
            let rows = out.len() / n;
            if rows == ROW_BLOCK {
                let (o0, rest) = out.split_at_mut(n);
                let (o1, rest) = rest.split_at_mut(n);
                let (o2, o3) = rest.split_at_mut(n);
                for (kk, w) in b.chunks_exact(n).enumerate() {
                    let (a0, a1, a2, a3) = (a[kk], a[k + kk], a[2 * k + kk], a[3 * k + kk]);
                    for ((((w, x0), x1), x2), x3) in w
                        .iter()
                        .zip(o0.iter_mut())
                        .zip(o1.iter_mut())
                        .zip(o2.iter_mut())
                        .zip(o3.iter_mut())
                    {
                        *x0 += a0 * w;
                        *x1 += a1 * w;
                        *x2 += a2 * w;
                        *x3 += a3 * w;
                    }
                }
            } else {
                for (row, o) in out.chunks_exact_mut(n).enumerate() {
                    for (kk, w) in b.chunks_exact(n).enumerate() {
                        let x = a[row * k + kk];
                        for (o, w) in o.iter_mut().zip(w) {
                            *o += x * w;
                        }
                    }
                }
            }
        });
    out
}

/// What the forward pass leaves for the backward one, time-major.
#[derive(Debug)]
struct Trace {
    dims: Dims,
    /// Activated gates `[T, B, 4H]` (i, f, g, o).
    gates: Vec<f32>,
    /// Hidden states `[T + 1, B, H]`, the initial one first.
    hidden: Vec<f32>,
    /// Cell states `[T + 1, B, H]`, the initial one first.
    cell: Vec<f32>,
}

impl Trace {
    /// Runs the recurrence on input products `xp` `[B, T, 4H]` (bias included) from `h0`,
    /// `c0` `[B, H]`.
    fn run(xp: &[f32], wh: &FlexTensor, h0: &[f32], c0: &[f32], dims: Dims) -> Self {
        let Dims { b, t, h } = dims;
        let (g4, bh) = (4 * h, b * h);
        let mut gates = vec![0.0f32; t * b * g4];
        let mut hidden = vec![0.0f32; (t + 1) * bh];
        let mut cell = vec![0.0f32; (t + 1) * bh];
        hidden[..bh].copy_from_slice(h0);
        cell[..bh].copy_from_slice(c0);
        let wh = values(wh);
        for step in 0..t {
            let z = step_product(&hidden[step * bh..(step + 1) * bh], b, h, &wh, g4);
            let gates = &mut gates[step * b * g4..(step + 1) * b * g4];
            let (before, after) = cell.split_at_mut((step + 1) * bh);
            let (c_prev, c_next) = (&before[step * bh..], &mut after[..bh]);
            let h_next = &mut hidden[(step + 1) * bh..(step + 2) * bh];
            for row in 0..b {
                let x = &xp[(row * t + step) * g4..(row * t + step + 1) * g4];
                let z = &z[row * g4..(row + 1) * g4];
                let g = &mut gates[row * g4..(row + 1) * g4];
                // Sigmoid for the gates i, f and o, tanh for the cell gate g.
                for (part, (g, (x, z))) in g
                    .chunks_exact_mut(h)
                    .zip(x.chunks_exact(h).zip(z.chunks_exact(h)))
                    .enumerate()
                {
                    let terms = g.iter_mut().zip(x.iter().zip(z));
                    if part == 2 {
                        terms.for_each(|(g, (x, z))| *g = tanh(x + z));
                    } else {
                        terms.for_each(|(g, (x, z))| *g = sigmoid(x + z));
                    }
                }
                for j in 0..h {
                    let (i, f, gg, o) = (g[j], g[h + j], g[2 * h + j], g[3 * h + j]);
                    let c = f * c_prev[row * h + j] + i * gg;
                    c_next[row * h + j] = c;
                    h_next[row * h + j] = o * tanh(c);
                }
            }
        }
        Self {
            dims,
            gates,
            hidden,
            cell,
        }
    }

    /// `[B, T, 2H]`: the hidden and cell state after every step, side by side.
    fn output(&self) -> FlexTensor {
        let Dims { b, t, h } = self.dims;
        let mut out = vec![0.0f32; b * t * 2 * h];
        for step in 0..t {
            let src = (step + 1) * b * h;
            for row in 0..b {
                let o = (row * t + step) * 2 * h;
                let s = src + row * h;
                out[o..o + h].copy_from_slice(&self.hidden[s..s + h]);
                out[o + h..o + 2 * h].copy_from_slice(&self.cell[s..s + h]);
            }
        }
        FlexTensor::from_data(TensorData::new(out, [b, t, 2 * h]))
    }

    /// The gradients of the input products `[B, T, 4H]`, the hidden weights `[H, 4H]`, and
    /// the initial hidden and cell states `[B, H]`, from the output's gradient `[B, T, 2H]`.
    fn backward(&self, grad: &[f32], wh: &FlexTensor) -> [Vec<f32>; 4] {
        let Dims { b, t, h } = self.dims;
        let (g4, bh) = (4 * h, b * h);
        let wt = transposed(wh);
        let wt = values(&wt);
        let mut dz = vec![0.0f32; t * b * g4];
        let mut dh = vec![0.0f32; bh];
        let mut dc = vec![0.0f32; bh];
        for step in (0..t).rev() {
            let gates = &self.gates[step * b * g4..(step + 1) * b * g4];
            let c_prev = &self.cell[step * bh..(step + 1) * bh];
            let c = &self.cell[(step + 1) * bh..(step + 2) * bh];
            let dz = &mut dz[step * b * g4..(step + 1) * b * g4];
            for row in 0..b {
                let o = (row * t + step) * 2 * h;
                let (gh, gc) = (&grad[o..o + h], &grad[o + h..o + 2 * h]);
                let g = &gates[row * g4..(row + 1) * g4];
                let d = &mut dz[row * g4..(row + 1) * g4];
                for j in 0..h {
                    let r = row * h + j;
                    let (i, f, gg, og) = (g[j], g[h + j], g[2 * h + j], g[3 * h + j]);
                    let tc = tanh(c[r]);
                    let dh_t = gh[j] + dh[r];
                    let dc_t = gc[j] + dc[r] + dh_t * og * (1.0 - tc * tc);
                    d[j] = dc_t * gg * i * (1.0 - i);
                    d[h + j] = dc_t * c_prev[r] * f * (1.0 - f);
                    d[2 * h + j] = dc_t * i * (1.0 - gg * gg);
                    d[3 * h + j] = dh_t * tc * og * (1.0 - og);
                    dc[r] = dc_t * f;
                }
            }
            dh = step_product(dz, b, g4, &wt, h);
        }
        let mut dxp = vec![0.0f32; b * t * g4];
        for step in 0..t {
            for row in 0..b {
                let s = (step * b + row) * g4;
                let o = (row * t + step) * g4;
                dxp[o..o + g4].copy_from_slice(&dz[s..s + g4]);
            }
        }
        // dW_h = Σ_t h_{t−1}ᵀ dz_t: the previous hidden states [T·B, H], transposed, by
        // dz [T·B, 4H].
        let prev = flex(self.hidden[..t * bh].to_vec(), [t * b, h]);
        let dz = flex(dz, [t * b, g4]);
        let dwh = Flex::float_matmul(Flex::float_transpose(prev), dz);
        [dxp, values(&dwh).into_owned(), dh, dc]
    }
}

/// The recurrence on autodiff tensors: one node with four parents.
fn tracked(
    xp: FloatTensor<Autodiff<Flex>>,
    wh: FloatTensor<Autodiff<Flex>>,
    h0: FloatTensor<Autodiff<Flex>>,
    c0: FloatTensor<Autodiff<Flex>>,
    dims: Dims,
) -> FloatTensor<Autodiff<Flex>> {
    let trace = Trace::run(
        &values(xp.primitive()),
        wh.primitive(),
        &values(h0.primitive()),
        &values(c0.primitive()),
        dims,
    );
    let out = trace.output();
    let weights = wh.primitive().clone();
    match LstmBackward
        .prepare::<NoCheckpointing>([xp.node(), wh.node(), h0.node(), c0.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish((Arc::new(trace), weights), out),
        OpsKind::UnTracked(prep) => prep.finish(out),
    }
}

#[derive(Debug)]
struct LstmBackward;

impl Backward<Flex, 4> for LstmBackward {
    /// The forward pass's trace and the hidden weights.
    type State = (Arc<Trace>, FlexTensor);

    fn backward(self, ops: Ops<Self::State, 4>, grads: &mut Gradients, _: &mut Checkpointer) {
        let (trace, wh) = ops.state;
        let grad = grads.consume::<Flex>(&ops.node);
        let grad = values(&grad);
        let Dims { b, t, h } = trace.dims;
        let shapes = [vec![b, t, 4 * h], vec![h, 4 * h], vec![b, h], vec![b, h]];
        let parents = ops.parents;
        if parents.iter().all(Option::is_none) {
            return;
        }
        let grads_in = trace.backward(&grad, &wh);
        for ((parent, g), shape) in parents.into_iter().zip(grads_in).zip(shapes) {
            if let Some(parent) = parent {
                grads.register::<Flex>(parent.id, FlexTensor::from_data(TensorData::new(g, shape)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LstmConfig;
    use burn::tensor::{Device, Distribution, Tolerance};

    fn setup(device: &Device) -> (Lstm, Tensor<3>, LstmState<2>) {
        let lstm = LstmConfig::new(6, 5, true).init(device);
        let x = Tensor::<3>::random([3, 4, 6], Distribution::Default, device);
        let state = LstmState::new(
            Tensor::random([3, 5], Distribution::Default, device),
            Tensor::random([3, 5], Distribution::Default, device),
        );
        (lstm, x, state)
    }

    fn close<const D: usize>(a: Tensor<D>, b: Tensor<D>) {
        a.into_data()
            .assert_approx_eq::<f32>(&b.into_data(), Tolerance::absolute(1e-5));
    }

    #[test]
    fn the_exponential_and_the_activations_hold_to_float_precision() {
        for i in -2000..=2000 {
            let x = i as f32 * 0.04;
            let (ours, std) = (exp(x), x.exp());
            assert!((ours - std).abs() <= 4.0 * f32::EPSILON * std, "exp({x})");
            assert!(
                (sigmoid(x) - 1.0 / (1.0 + (-x).exp())).abs() < 1e-6,
                "σ({x})"
            );
            assert!((tanh(x) - x.tanh()).abs() < 1e-6, "tanh({x})");
        }
        assert!(exp(-200.0) >= 0.0 && exp(-200.0) < 1e-37);
        assert!(exp(200.0).is_finite());
    }

    #[test]
    fn the_sequence_and_its_last_state_are_burns() {
        let device = Device::flex();
        let (lstm, x, state) = setup(&device);
        assert!(is_plain(&lstm) && matches!(FlexPath::of(&x), Some(FlexPath::Plain)));
        for state in [None, Some(state)] {
            let (ours, ours_state) = lstm_sequence(&lstm, x.clone(), state.clone());
            let (theirs, theirs_state) = lstm.forward(x.clone(), state);
            close(ours, theirs);
            close(ours_state.hidden, theirs_state.hidden);
            close(ours_state.cell, theirs_state.cell);
        }
    }

    #[test]
    fn every_gradient_is_burns() {
        let device = Device::flex().autodiff();
        let (lstm, x, state) = setup(&device);
        let x = x.require_grad();
        assert!(is_plain(&lstm) && matches!(FlexPath::of(&x), Some(FlexPath::Tracked)));
        let (c0, h0) = (state.cell.require_grad(), state.hidden.require_grad());
        let state = LstmState::new(c0.clone(), h0.clone());
        let w = Tensor::<3>::random([3, 4, 5], Distribution::Default, &device);
        let wc = Tensor::<2>::random([3, 5], Distribution::Default, &device);
        // A loss on every hidden state and on the last cell state.
        let loss = |(out, s): (Tensor<3>, LstmState<2>)| {
            (out * w.clone()).sum() + (s.cell * wc.clone()).sum()
        };
        let ours = loss(lstm_sequence(&lstm, x.clone(), Some(state.clone()))).backward();
        let theirs = loss(lstm.forward(x.clone(), Some(state))).backward();
        close(x.grad(&ours).unwrap(), x.grad(&theirs).unwrap());
        close(h0.grad(&ours).unwrap(), h0.grad(&theirs).unwrap());
        close(c0.grad(&ours).unwrap(), c0.grad(&theirs).unwrap());
        for gate in gates(&lstm) {
            for linear in [&gate.input_transform, &gate.hidden_transform] {
                let w = linear.weight.val();
                close(w.grad(&ours).unwrap(), w.grad(&theirs).unwrap());
                let b = linear.bias.as_ref().unwrap().val();
                close(b.grad(&ours).unwrap(), b.grad(&theirs).unwrap());
            }
        }
    }

    #[test]
    fn an_lstm_of_another_kind_runs_burns_own_forward() {
        let device = Device::flex();
        let lstm = LstmConfig::new(6, 5, true)
            .with_clip(Some(0.1))
            .init(&device);
        let x = Tensor::<3>::random([2, 3, 6], Distribution::Default, &device);
        assert!(!is_plain(&lstm));
        let (ours, _) = lstm_sequence(&lstm, x.clone(), None);
        let (theirs, _) = lstm.forward(x, None);
        let (a, b) = (ours.into_data(), theirs.into_data());
        assert_eq!(
            a.try_to_vec::<f32>().unwrap(),
            b.try_to_vec::<f32>().unwrap()
        );
    }
}
