//! What turns a batch of crops into per-step features for the actor and critic heads.

use burn::module::{Module, ModuleDisplay};
use burn::tensor::Tensor;

/// The observations of a batch of `B` crops of `T` steps, as tensors on one device.
pub trait EncoderInput: Clone + Send {
    /// The same observations without autodiff tracking (for the target networks).
    fn inner(&self) -> Self;
}

/// Maps the observations of `B × T` crop steps to features `[B·T, F]`, row `b·T + t` for step
/// `t` of crop `b` (a recurrent encoder runs along `t` within each crop, from a zero state).
pub trait Encoder: Module + ModuleDisplay {
    /// The observations it reads.
    type Input: EncoderInput;
    /// Features per step, `F`.
    fn features(&self) -> usize;
    /// `[B·T, F]` features of `input`.
    fn forward(&self, input: &Self::Input) -> Tensor<2>;
}

/// State vectors `[B·T, S]` (control tasks).
#[derive(Debug, Clone)]
pub struct StateInput {
    /// `[B·T, S]`.
    pub obs: Tensor<2>,
}

impl EncoderInput for StateInput {
    fn inner(&self) -> Self {
        Self {
            obs: self.obs.clone().inner(),
        }
    }
}

/// The identity on state vectors: the heads see the state itself (the MLP variant of SAC).
#[derive(Module, Debug)]
pub struct StateEncoder {
    dim: usize,
}

impl StateEncoder {
    /// An encoder of `dim`-float states.
    pub fn new(dim: usize) -> Self {
        Self { dim }
    }
}

impl Encoder for StateEncoder {
    type Input = StateInput;

    fn features(&self) -> usize {
        self.dim
    }

    fn forward(&self, input: &StateInput) -> Tensor<2> {
        input.obs.clone()
    }
}
