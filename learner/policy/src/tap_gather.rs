//! The windows of a convolution gathered as rows ("im2col" inside the graph), with its own
//! backward pass on burn's CPU backend.
//!
//! A convolution without padding is then one matrix product of the gathered rows by its
//! weights. burn's autodiff would take the gather's gradient through a scatter that is several
//! times slower than the convolution it replaces; here the backward pass is the gather's
//! adjoint ([`TapIndex::scatter`]), one pass over the gradient. On other backends the gather
//! is burn's `select`, differentiated by burn.

use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Flex};
use burn::tensor::{Int, Tensor, TensorData};

use crate::flex_path::{FlexPath, flex, values};

use crate::tap_index::TapIndex;

/// `x` `[N, sources, C]` → `[N, positions, taps · C]`: for every output position of `index`,
/// the rows of its taps side by side (taps major, channels minor).
pub fn gather_taps(x: Tensor<3>, index: &Arc<TapIndex>) -> Tensor<3> {
    let [n, _, c] = x.dims();
    let (p, k) = (index.positions(), index.taps());
    let out = match FlexPath::of(&x) {
        Some(FlexPath::Plain) => x
            .clone()
            .try_into_primitive::<Flex>()
            .ok()
            .map(|t| Tensor::from_primitive::<Flex>(flex_gather(&t, index, n, c))),
        Some(FlexPath::Tracked) => x
            .clone()
            .try_into_primitive::<Autodiff<Flex>>()
            .ok()
            .map(|t| Tensor::from_primitive::<Autodiff<Flex>>(tracked_gather(t, index, n, c))),
        None => None,
    };
    out.unwrap_or_else(|| {
        let rows: Vec<i64> = index.rows().iter().map(|&r| i64::from(r)).collect();
        let len = rows.len();
        let rows = Tensor::<1, Int>::from_data(TensorData::new(rows, [len]), &x.device());
        x.select(1, rows)
    })
    .reshape([n, p, k * c])
}

fn flex_gather(x: &FlexTensor, index: &TapIndex, n: usize, c: usize) -> FlexTensor {
    let rows = index.rows().len();
    let out = match x.as_slice::<f32>() {
        Some(v) => index.gather(v, n, c),
        None => index.gather(&values(x), n, c),
    };
    flex(out, [n, rows, c])
}

/// The gather on an autodiff tensor, its backward pass the scatter.
fn tracked_gather(
    x: FloatTensor<Autodiff<Flex>>,
    index: &Arc<TapIndex>,
    n: usize,
    c: usize,
) -> FloatTensor<Autodiff<Flex>> {
    let out = flex_gather(x.primitive(), index, n, c);
    match GatherBackward
        .prepare::<NoCheckpointing>([x.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish((Arc::clone(index), n, c), out),
        OpsKind::UnTracked(prep) => prep.finish(out),
    }
}

#[derive(Debug)]
struct GatherBackward;

impl Backward<Flex, 1> for GatherBackward {
    /// The table, the maps and the channels.
    type State = (Arc<TapIndex>, usize, usize);

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let (index, n, c) = ops.state;
        let grad = grads.consume::<Flex>(&ops.node);
        let [parent] = ops.parents;
        if let Some(parent) = parent {
            let dx = index.scatter(&values(&grad), n, c);
            grads.register::<Flex>(parent.id, flex(dx, [n, index.sources(), c]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::patches::Patches;
    use burn::tensor::{Device, Distribution};

    fn index() -> Arc<TapIndex> {
        Arc::new(TapIndex::conv_2d(
            Patches {
                kernel: 3,
                stride: 2,
            },
            7,
        ))
    }

    /// burn's own `select`, differentiated by burn: the reference.
    fn reference(x: Tensor<3>, index: &TapIndex) -> Tensor<3> {
        let [n, _, c] = x.dims();
        let rows: Vec<i64> = index.rows().iter().map(|&r| i64::from(r)).collect();
        let len = rows.len();
        let rows = Tensor::<1, Int>::from_data(TensorData::new(rows, [len]), &x.device());
        x.select(1, rows)
            .reshape([n, index.positions(), index.taps() * c])
    }

    #[test]
    fn the_gather_and_its_gradient_are_burns_select_and_its_gradient() {
        let device = Device::flex().autodiff();
        let index = index();
        let x = Tensor::<3>::random([4, 49, 5], Distribution::Default, &device).require_grad();
        assert!(matches!(FlexPath::of(&x), Some(FlexPath::Tracked)));
        let w = Tensor::<3>::random([4, index.positions(), 45], Distribution::Default, &device);
        let ours = gather_taps(x.clone(), &index);
        let theirs = reference(x.clone(), &index);
        assert_eq!(ours.dims(), [4, 9, 45]);
        let (a, b) = (ours.clone().into_data(), theirs.clone().into_data());
        assert_eq!(
            a.try_to_vec::<f32>().unwrap(),
            b.try_to_vec::<f32>().unwrap()
        );
        let g1 = (ours * w.clone()).sum().backward();
        let g2 = (theirs * w).sum().backward();
        let (g1, g2) = (x.grad(&g1).unwrap(), x.grad(&g2).unwrap());
        g1.into_data()
            .assert_approx_eq::<f32>(&g2.into_data(), Default::default());
    }

    #[test]
    fn plain_tensors_take_the_same_gather() {
        let device = Device::flex();
        let index = index();
        let x = Tensor::<3>::random([3, 49, 2], Distribution::Default, &device);
        assert!(matches!(FlexPath::of(&x), Some(FlexPath::Plain)));
        let strided = x.clone().swap_dims(0, 1).swap_dims(0, 1);
        let a = gather_taps(strided, &index).into_data();
        let b = reference(x, &index).into_data();
        assert_eq!(
            a.try_to_vec::<f32>().unwrap(),
            b.try_to_vec::<f32>().unwrap()
        );
    }

    #[test]
    fn an_untracked_input_on_an_autodiff_device_keeps_no_graph() {
        let device = Device::flex().autodiff();
        let index = index();
        let x = Tensor::<3>::random([2, 49, 2], Distribution::Default, &device);
        let y = gather_taps(x, &index);
        assert!(!y.is_require_grad());
    }
}
