//! A [`TapConv`](crate::TapConv) as one operation on burn's CPU backend: the taps gathered,
//! one matrix product by the weights and the bias added, forward; the weights' gradient as
//! one product of the gathered taps' transpose, the input's as products by the weights'
//! transpose over blocks of rows, scattered back, backward.
//!
//! The blocks of rows: burn's CPU product of a tall `[rows, out]` by `[out, taps · C]` (as
//! `[16000, 32] × [32, 144]` for the image trunk's second convolution) runs several times
//! slower than the same product cut into blocks of a couple of thousand rows.

use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Flex};
use burn::tensor::Tensor;

use crate::flex_path::{FlexPath, flex, owned, transposed, values};
use crate::tap_index::TapIndex;

/// Rows of one block of the input-gradient product.
const ROW_BLOCK: usize = 2048;

/// `x` `[N, sources, C]` convolved by `weight` `[taps · C, out]` and `bias` `[out]`:
/// `[N, positions, out]`. `None` off the CPU fast path (the caller composes burn's
/// operations instead).
pub(crate) fn tap_product(
    x: &Tensor<3>,
    weight: &Tensor<2>,
    bias: &Tensor<1>,
    index: &Arc<TapIndex>,
) -> Option<Tensor<3>> {
    let [n, _, c] = x.dims();
    let dims = Dims {
        n,
        c,
        out: weight.dims()[1],
    };
    match FlexPath::of(x)? {
        FlexPath::Plain => {
            let x = x.clone().try_into_primitive::<Flex>().ok()?;
            let w = weight.clone().try_into_primitive::<Flex>().ok()?;
            let b = bias.clone().try_into_primitive::<Flex>().ok()?;
            let (out, _) = forward(&x, &w, &b, index, dims);
            Some(Tensor::from_primitive::<Flex>(out))
        }
        FlexPath::Tracked => {
            let x = x.clone().try_into_primitive::<Autodiff<Flex>>().ok()?;
            let w = weight.clone().try_into_primitive::<Autodiff<Flex>>().ok()?;
            let b = bias.clone().try_into_primitive::<Autodiff<Flex>>().ok()?;
            Some(Tensor::from_primitive::<Autodiff<Flex>>(tracked(
                x, w, b, index, dims,
            )))
        }
    }
}

/// Maps, input channels, output channels.
#[derive(Debug, Clone, Copy)]
struct Dims {
    n: usize,
    c: usize,
    out: usize,
}

/// The output `[N, positions, out]` and the gathered taps `[N · positions, taps · C]`.
fn forward(
    x: &FlexTensor,
    w: &FlexTensor,
    b: &FlexTensor,
    index: &TapIndex,
    dims: Dims,
) -> (FlexTensor, FlexTensor) {
    let Dims { n, c, out } = dims;
    let rows = n * index.positions();
    let cols = flex(index.gather(&values(x), n, c), [rows, index.taps() * c]);
    let mut y = owned(Flex::float_matmul(cols.clone(), w.clone()));
    let bias = values(b);
    for row in y.storage_mut::<f32>().chunks_exact_mut(out) {
        for (v, b) in row.iter_mut().zip(bias.iter()) {
            *v += b;
        }
    }
    (y.reshape([n, index.positions(), out].into()), cols)
}

fn tracked(
    x: FloatTensor<Autodiff<Flex>>,
    w: FloatTensor<Autodiff<Flex>>,
    b: FloatTensor<Autodiff<Flex>>,
    index: &Arc<TapIndex>,
    dims: Dims,
) -> FloatTensor<Autodiff<Flex>> {
    let (out, cols) = forward(x.primitive(), w.primitive(), b.primitive(), index, dims);
    let weight = w.primitive().clone();
    match TapProductBackward
        .prepare::<NoCheckpointing>([x.node(), w.node(), b.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(
            State {
                index: Arc::clone(index),
                cols,
                weight,
                dims,
            },
            out,
        ),
        OpsKind::UnTracked(prep) => prep.finish(out),
    }
}

/// What the backward pass needs: the table, the gathered taps and the weights.
#[derive(Debug, Clone)]
struct State {
    index: Arc<TapIndex>,
    cols: FlexTensor,
    weight: FlexTensor,
    dims: Dims,
}

#[derive(Debug)]
struct TapProductBackward;

impl Backward<Flex, 3> for TapProductBackward {
    type State = State;

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let State {
            index,
            cols,
            weight,
            dims: Dims { n, c, out },
        } = ops.state;
        let grad = grads.consume::<Flex>(&ops.node);
        let g = values(&grad);
        let [px, pw, pb] = ops.parents;
        let (rows, width) = (n * index.positions(), index.taps() * c);
        if let Some(pw) = pw {
            let g = grad.reshape([rows, out].into());
            let dw = Flex::float_matmul(Flex::float_transpose(cols), g);
            grads.register::<Flex>(pw.id, dw);
        }
        if let Some(pb) = pb {
            let mut db = vec![0.0f32; out];
            for row in g.chunks_exact(out) {
                for (d, v) in db.iter_mut().zip(row) {
                    *d += v;
                }
            }
            grads.register::<Flex>(pb.id, flex(db, [out]));
        }
        if let Some(px) = px {
            let wt = transposed(&weight);
            let mut dcols = Vec::with_capacity(rows * width);
            for block in g.chunks(ROW_BLOCK * out) {
                let block = flex(block.to_vec(), [block.len() / out, out]);
                dcols.extend_from_slice(&values(&Flex::float_matmul(block, wt.clone())));
            }
            let dx = index.scatter(&dcols, n, c);
            grads.register::<Flex>(px.id, flex(dx, [n, index.sources(), c]));
        }
    }
}
