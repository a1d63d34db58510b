//! Twin Q networks, `Q₁(o, a)` and `Q₂(o, a)`.

use burn::module::Module;
use burn::tensor::{Device, Tensor};

use crate::mlp::{Mlp, MlpConfig};

/// Sizes of a [`TwinCritic`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TwinCriticConfig {
    /// Observation features.
    pub obs: usize,
    /// Action dimensions.
    pub act: usize,
    /// Hidden layer widths of each network (default two of 256).
    pub hidden: Vec<usize>,
}

impl TwinCriticConfig {
    /// Critics of observations of `obs` features and actions of `act` dimensions.
    pub fn new(obs: usize, act: usize) -> Self {
        Self {
            obs,
            act,
            hidden: vec![256, 256],
        }
    }

    /// The two networks, initialised on `device` (independently).
    pub fn init(&self, device: &Device) -> TwinCritic {
        let net = || {
            MlpConfig::new(self.obs + self.act, 1)
                .with_hidden(&self.hidden)
                .init(device)
        };
        TwinCritic {
            q1: net(),
            q2: net(),
        }
    }

    /// The two networks, initialised on `device` from `seed` alone
    /// ([`MlpConfig::init_seeded`]).
    pub fn init_seeded(&self, device: &Device, seed: u64) -> TwinCritic {
        let net = |s: u64| {
            MlpConfig::new(self.obs + self.act, 1)
                .with_hidden(&self.hidden)
                .init_seeded(device, s)
        };
        TwinCritic {
            q1: net(sacnav_shared::mix64(seed ^ 1)),
            q2: net(sacnav_shared::mix64(seed ^ 2)),
        }
    }
}

/// Two independent Q networks over the concatenated observation and action.
#[derive(Module, Debug)]
pub struct TwinCritic {
    q1: Mlp,
    q2: Mlp,
}

impl TwinCritic {
    /// `Q₁` and `Q₂`, each `[N, 1]`, for observations `[N, obs]` and actions `[N, act]`.
    pub fn forward(&self, obs: Tensor<2>, act: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let x = Tensor::cat(vec![obs, act], 1);
        (self.q1.forward(x.clone()), self.q2.forward(x))
    }
}
