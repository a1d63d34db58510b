//! The actor and the critics of SAC as modules: an encoder and the heads over its features.

use burn::module::Module;
use burn::tensor::Tensor;

use crate::encoder::Encoder;
use crate::gaussian_actor::GaussianActor;
use crate::twin_critic::TwinCritic;

/// The actor: an encoder and a squashed Gaussian head over its features.
#[derive(Module, Debug)]
pub struct SacActor<E: Encoder> {
    /// Observations to features.
    pub enc: E,
    /// Features to the action distribution.
    pub head: GaussianActor,
}

impl<E: Encoder> SacActor<E> {
    /// Actions `[N, A]` in (−1, 1) and log-probabilities `[N, 1]` for the `N` steps of
    /// `input`, with standard normal `noise` `[N, A]`.
    pub fn sample(&self, input: &E::Input, noise: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        self.head.sample(self.enc.forward(input), noise)
    }

    /// Deterministic actions `[N, A]`.
    pub fn mode(&self, input: &E::Input) -> Tensor<2> {
        self.head.mode(self.enc.forward(input))
    }
}

/// The critics: an encoder and twin Q heads over its features and the action.
#[derive(Module, Debug)]
pub struct SacCritic<E: Encoder> {
    /// Observations to features.
    pub enc: E,
    /// `Q₁`, `Q₂` of features and action.
    pub heads: TwinCritic,
}
