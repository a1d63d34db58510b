//! Polyak averaging of a target network towards its online network.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;

/// Moves every parameter of `target` towards the same parameter of `online`:
/// `target ← τ·online + (1 − τ)·target`. Both must be the same module type (their parameters
/// are visited in the same order); the result is detached from any autodiff graph.
pub fn polyak_update<M: Module>(target: M, online: &M, tau: f32) -> M {
    let mut collect = Collect(Vec::new());
    online.visit(&mut collect);
    let mut mix = Mix {
        online: collect.0.into_iter(),
        tau,
    };
    target.map(&mut mix)
}

/// Every float parameter, flattened, in visit order.
struct Collect(Vec<Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let n = t.shape().num_elements();
        self.0.push(t.reshape([n]));
    }
}

struct Mix {
    online: std::vec::IntoIter<Tensor<1>>,
    tau: f32,
}

impl ModuleMapper for Mix {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(online) = self.online.next() else {
            return param;
        };
        let tau = self.tau;
        param.map(|t| {
            let dims = t.dims();
            let o: Tensor<D> = online.reshape(dims);
            sacnav_policy::lerp(t, &o, tau).detach()
        })
    }
}
