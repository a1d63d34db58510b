//! The CPU fast path of this crate's own kernels: which tensors take it, and moving values
//! in and out of burn's CPU tensors.

use std::borrow::Cow;

use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::{DispatchDevice, Flex, GradientCheckpointingStrategy};
use burn::tensor::{DType, Tensor, TensorData};

/// The fast paths: a plain CPU tensor, or one tracked by autodiff without checkpointing.
pub(crate) enum FlexPath {
    /// A tensor of burn's CPU backend without autodiff.
    Plain,
    /// A tensor of burn's CPU backend under autodiff, without gradient checkpointing.
    Tracked,
}

impl FlexPath {
    /// The path `x` takes; `None`: another backend, another float type or checkpointing,
    /// which run burn's own operations.
    pub(crate) fn of<const D: usize>(x: &Tensor<D>) -> Option<Self> {
        if x.dtype() != DType::F32 {
            return None;
        }
        let device = x.device();
        match device.as_dispatch() {
            DispatchDevice::Flex(_) => Some(Self::Plain),
            DispatchDevice::Autodiff(_) => {
                let inner = device.clone().inner();
                let flex = matches!(inner.as_dispatch(), DispatchDevice::Flex(_));
                let strategy = device.gradient_checkpointing_strategy();
                (flex && strategy == Some(GradientCheckpointingStrategy::Disabled))
                    .then_some(Self::Tracked)
            }
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }

    /// The CPU tensor under `x` when `x` is a plain float CPU tensor (another handle to its
    /// buffer: drop `x` before [`owned`] to write that buffer in place); `None` otherwise.
    pub(crate) fn plain<const D: usize>(x: &Tensor<D>) -> Option<FlexTensor> {
        match Self::of(x)? {
            Self::Plain => x.clone().try_into_primitive::<Flex>().ok(),
            Self::Tracked => None,
        }
    }
}

/// The values of a float CPU tensor in row-major order: borrowed when it is stored so, else
/// copied.
pub(crate) fn values(t: &FlexTensor) -> Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(v) => Cow::Borrowed(v),
        None => Cow::Owned(t.to_contiguous().storage::<f32>().to_vec()),
    }
}

/// `t` as a row-major float CPU tensor that this caller alone holds, to write in place.
pub(crate) fn owned(t: FlexTensor) -> FlexTensor {
    if t.is_unique() && t.is_contiguous() {
        t
    } else {
        t.to_contiguous()
    }
}

/// The transpose of a 2-D CPU tensor, stored row-major.
pub(crate) fn transposed(t: &FlexTensor) -> FlexTensor {
    Flex::float_transpose(t.clone()).to_contiguous()
}

/// A CPU tensor of `shape` holding `values`.
pub(crate) fn flex<const D: usize>(values: Vec<f32>, shape: [usize; D]) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape))
}
