//! The actor: a tanh-squashed diagonal Gaussian policy over actions in (−1, 1).

use burn::module::Module;
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Tensor};
use sacnav_shared::SplitMix64;

use crate::mlp::{Mlp, MlpConfig};

/// Smallest log standard deviation of the pre-squash Gaussian.
const LOG_STD_MIN: f32 = -5.0;
/// Largest log standard deviation.
const LOG_STD_MAX: f32 = 2.0;

/// `n` standard normal values from `rng` (Box–Muller, two per pair of uniforms): the noise of
/// reparameterised samples, drawn from the caller's own generator so runs are reproducible.
pub fn standard_normals(rng: &mut SplitMix64, n: usize) -> Vec<f32> {
    let mut v = Vec::with_capacity(n + 1);
    while v.len() < n {
        let u1 = rng.unit_f32().max(1e-7);
        let u2 = rng.unit_f32();
        let r = (-2.0 * u1.ln()).sqrt();
        let th = 2.0 * std::f32::consts::PI * u2;
        v.push(r * th.cos());
        v.push(r * th.sin());
    }
    v.truncate(n);
    v
}

/// Sizes of a [`GaussianActor`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GaussianActorConfig {
    /// Observation features.
    pub obs: usize,
    /// Action dimensions.
    pub act: usize,
    /// Hidden layer widths (default two of 256).
    pub hidden: Vec<usize>,
}

impl GaussianActorConfig {
    /// An actor for `obs` features and `act` action dimensions.
    pub fn new(obs: usize, act: usize) -> Self {
        Self {
            obs,
            act,
            hidden: vec![256, 256],
        }
    }

    /// The actor, initialised on `device`.
    pub fn init(&self, device: &Device) -> GaussianActor {
        GaussianActor {
            net: self.mlp().init(device),
            act: self.act,
        }
    }

    /// The actor, initialised on `device` from `seed` alone ([`MlpConfig::init_seeded`]).
    pub fn init_seeded(&self, device: &Device, seed: u64) -> GaussianActor {
        GaussianActor {
            net: self.mlp().init_seeded(device, seed),
            act: self.act,
        }
    }

    fn mlp(&self) -> MlpConfig {
        MlpConfig::new(self.obs, 2 * self.act).with_hidden(&self.hidden)
    }
}

/// `π(a | o)`: an MLP gives the mean and log standard deviation of a Gaussian over `u`, and the
/// action is `a = tanh(u)`.
#[derive(Module, Debug)]
pub struct GaussianActor {
    net: Mlp,
    act: usize,
}

impl GaussianActor {
    /// Mean and log standard deviation, each `[N, act]`, for observations `[N, obs]`.
    fn distribution(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = self.net.forward(obs);
        let mean = out.clone().narrow(1, 0, self.act);
        let raw = out.narrow(1, self.act, self.act);
        // Squashed into [LOG_STD_MIN, LOG_STD_MAX] smoothly.
        let log_std = tanh(raw)
            .add_scalar(1.0)
            .mul_scalar(0.5 * (LOG_STD_MAX - LOG_STD_MIN))
            .add_scalar(LOG_STD_MIN);
        (mean, log_std)
    }

    /// A reparameterised sample: observations `[N, obs]` and standard normal noise
    /// `[N, act]` give actions `[N, act]` in (−1, 1) and their log-probabilities `[N, 1]`
    /// (with the tanh change of variables).
    pub fn sample(&self, obs: Tensor<2>, noise: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let (mean, log_std) = self.distribution(obs);
        let u = mean + log_std.clone().exp() * noise.clone();
        let gaussian = noise
            .square()
            .mul_scalar(-0.5)
            .sub(log_std)
            .sub_scalar(0.5 * (2.0 * std::f32::consts::PI).ln())
            .sum_dim(1);
        // log(1 − tanh(u)²) = 2 (ln 2 − u − softplus(−2u)), stable for large |u|.
        let squash = u
            .clone()
            .neg()
            .sub(softplus(u.clone().mul_scalar(-2.0), 1.0))
            .add_scalar(std::f32::consts::LN_2)
            .mul_scalar(2.0)
            .sum_dim(1);
        (tanh(u), gaussian - squash)
    }

    /// The deterministic action `tanh(mean)`, `[N, act]`, for observations `[N, obs]`.
    pub fn mode(&self, obs: Tensor<2>) -> Tensor<2> {
        tanh(self.distribution(obs).0)
    }

    /// Action dimensions.
    pub fn act_dim(&self) -> usize {
        self.act
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::TensorData;

    use super::*;

    #[test]
    fn log_probability_is_the_squashed_gaussian_density() {
        let device = Device::flex();
        let actor = GaussianActorConfig {
            hidden: vec![8],
            ..GaussianActorConfig::new(2, 1)
        }
        .init_seeded(&device, 7);
        let obs = Tensor::<2>::from_data(TensorData::new(vec![0.3f32, -0.7], [1, 2]), &device);
        let (mean, log_std) = actor.distribution(obs.clone());
        let (m, ls) = (mean.into_scalar::<f32>(), log_std.into_scalar::<f32>());
        for eps in [0.0f32, 1.3, -2.1] {
            let noise = Tensor::<2>::from_data(TensorData::new(vec![eps], [1, 1]), &device);
            let (a, logp) = actor.sample(obs.clone(), noise);
            let u = m + ls.exp() * eps;
            let density = (-0.5 * eps * eps - ls - 0.5 * (2.0 * std::f32::consts::PI).ln())
                - (1.0 - u.tanh().powi(2)).ln();
            let (a, logp) = (a.into_scalar::<f32>(), logp.into_scalar::<f32>());
            assert!((a - u.tanh()).abs() < 1e-6, "{a} vs {}", u.tanh());
            assert!((logp - density).abs() < 1e-4, "{logp} vs {density}");
        }
        assert!((LOG_STD_MIN..=LOG_STD_MAX).contains(&ls));
    }
}
