//! Initialisation from a seed alone, independent of burn's global generator.
//!
//! burn draws initial weights from one generator per backend, shared by every thread, so two
//! networks built at the same time (tests, a learner next to a policy) do not get the same
//! weights from the same seed. [`reseed`] redraws every weight and bias of the linear and
//! convolution layers of a module from a [`SplitMix64`] seeded by the caller, in the module's
//! field order, uniformly within ±1/√fan-in: burn's and PyTorch's default bound for these
//! layers. Normalisation parameters (constant at initialisation) are left as they are.

use burn::module::{Module, ModuleMapper, Param};
use burn::tensor::{Tensor, TensorData};
use sacnav_shared::SplitMix64;

/// `module` with the weights and biases of its `Linear`, `Conv1d` and `Conv2d` layers drawn
/// from `seed` alone.
///
/// ```
/// use burn::nn::LinearConfig;
/// use burn::tensor::Device;
/// use sacnav_policy::reseed;
///
/// let device = Device::flex();
/// let a = reseed(LinearConfig::new(4, 3).init(&device), 7);
/// let b = reseed(LinearConfig::new(4, 3).init(&device), 7);
/// assert_eq!(a.weight.val().into_data(), b.weight.val().into_data());
/// ```
pub fn reseed<M: Module>(module: M, seed: u64) -> M {
    let mut mapper = SeededInit {
        rng: SplitMix64::new(seed),
        containers: Vec::new(),
        fan_in: 1,
    };
    module.map(&mut mapper)
}

/// The mapper behind [`reseed`].
struct SeededInit {
    rng: SplitMix64,
    /// Container types entered, innermost last.
    containers: Vec<String>,
    /// Fan-in of the last weight seen, for the bias that follows it.
    fan_in: usize,
}

impl ModuleMapper for SeededInit {
    fn enter_module(&mut self, _name: &str, container_type: &str) {
        self.containers.push(container_type.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.containers.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let layer = self.containers.last().map(String::as_str);
        let dims = param.lazy_shape().dims::<D>();
        let fan_in = match (layer, D) {
            // Linear weights are [in, out].
            (Some("Struct:Linear"), 2) => dims[0],
            // Convolution weights are [out, in / groups, kernel...].
            (Some("Struct:Conv1d" | "Struct:Conv2d"), d) if d >= 3 => dims[1..].iter().product(),
            // A bias follows its weight.
            (Some("Struct:Linear" | "Struct:Conv1d" | "Struct:Conv2d"), 1) => self.fan_in,
            _ => return param,
        };
        if D > 1 {
            self.fan_in = fan_in;
        }
        let bound = 1.0 / (fan_in.max(1) as f32).sqrt();
        let n: usize = dims.iter().product();
        let values: Vec<f32> = (0..n)
            .map(|_| (self.rng.unit_f32() * 2.0 - 1.0) * bound)
            .collect();
        param.map(|old| {
            let grad = old.is_require_grad();
            Tensor::from_data(TensorData::new(values, dims), &old.device()).set_require_grad(grad)
        })
    }
}
