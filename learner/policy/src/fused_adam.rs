//! Adam whose step on burn's CPU backend is one pass over a parameter and its two moments.
//!
//! burn's `Adam` computes a step as about a dozen tensor operations (scale, square, add, square
//! root, divide, ...), each a pass over the parameter with a buffer of its own; the learner's
//! three optimizers step about a hundred tensors per update. [`FusedAdam`] does the same
//! arithmetic in the same order in one loop per tensor, written into the buffers of the
//! parameter and its two moments where no one else holds them (else into a copy). Its state
//! is burn's [`AdamState`], so an optimizer record reads the same either way, and every other
//! backend runs burn's `Adam` unchanged.
//!
//! ```
//! use burn::module::Module;
//! use burn::nn::LinearConfig;
//! use burn::optim::{GradientsParams, ModuleOptimizer};
//! use burn::tensor::{Device, Tensor};
//! use sacnav_policy::FusedAdam;
//!
//! let device = Device::flex().autodiff();
//! let mut layer = LinearConfig::new(3, 2).init(&device);
//! let mut opt = ModuleOptimizer::from(FusedAdam::default());
//! let x = Tensor::<2>::ones([4, 3], &device);
//! let grads = layer.forward(x).square().sum().backward();
//! let grads = GradientsParams::from_grads(grads, &layer);
//! layer = opt.step(1e-3, layer, grads);
//! assert_eq!(layer.weight.dims(), [3, 2]);
//! ```

use burn::backend::Flex;
use burn::backend::flex::FlexTensor;
use burn::optim::{AdamConfig, AdamState, AdaptiveMomentumState, LearningRate, Optimizer};
use burn::tensor::{Device, Tensor};

use crate::flex_path::{FlexPath, owned, values};

/// Adam (Kingma and Ba) with burn's defaults and burn's arithmetic: `β₁` 0.9, `β₂` 0.999,
/// `ε` 1e-5 added to `√v̂` in the bias-corrected form burn uses, no weight decay, no AMSGrad.
#[derive(Clone)]
pub struct FusedAdam {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    /// burn's own Adam with the same constants, for every tensor off the CPU path.
    fallback: burn::optim::Adam,
}

impl std::fmt::Debug for FusedAdam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FusedAdam")
            .field("beta_1", &self.beta_1)
            .field("beta_2", &self.beta_2)
            .field("epsilon", &self.epsilon)
            .finish_non_exhaustive()
    }
}

impl Default for FusedAdam {
    fn default() -> Self {
        Self::new(0.9, 0.999, 1e-5)
    }
}

impl FusedAdam {
    /// Adam with moment decays `beta_1`, `beta_2` and `epsilon`.
    pub fn new(beta_1: f32, beta_2: f32, epsilon: f32) -> Self {
        let fallback = AdamConfig::new()
            .with_beta_1(beta_1)
            .with_beta_2(beta_2)
            .with_epsilon(epsilon)
            .build();
        Self {
            beta_1,
            beta_2,
            epsilon,
            fallback,
        }
    }

    /// One step on CPU tensors: the new parameter and state, or the three given back
    /// untouched when any of them is not a plain float CPU tensor of the parameter's shape.
    /// The given handles are dropped before the loop, so buffers held by no one else are
    /// written where they lie.
    #[allow(clippy::type_complexity)]
    fn step_flex<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<AdamState<D>>,
    ) -> Result<(Tensor<D>, AdamState<D>), Box<(Tensor<D>, Tensor<D>, Option<AdamState<D>>)>> {
        let Some(parts) = FlexStep::of(&tensor, &grad, state.as_ref()) else {
            return Err(Box::new((tensor, grad, state)));
        };
        drop((tensor, grad, state));
        Ok(parts.run(self, lr))
    }
}

/// The CPU tensors of one step, each another handle to the buffer it was read from.
struct FlexStep {
    param: FlexTensor,
    grad: FlexTensor,
    /// The step count and the two moments so far; `None` before the first step.
    moments: Option<(usize, FlexTensor, FlexTensor)>,
}

impl FlexStep {
    /// The parts of a step, when every tensor is a plain float CPU tensor of one shape and
    /// the state has no AMSGrad maximum.
    fn of<const D: usize>(
        tensor: &Tensor<D>,
        grad: &Tensor<D>,
        state: Option<&AdamState<D>>,
    ) -> Option<Self> {
        let param = FlexPath::plain(tensor)?;
        let grad = FlexPath::plain(grad)?;
        let moments = match state {
            Some(s) if s.momentum.max_moment_2.is_none() => Some((
                s.momentum.time,
                FlexPath::plain(&s.momentum.moment_1)?,
                FlexPath::plain(&s.momentum.moment_2)?,
            )),
            Some(_) => return None,
            None => None,
        };
        let shape = param.layout().shape();
        let same = |t: &FlexTensor| t.layout().shape() == shape;
        let moments_same = moments.as_ref().is_none_or(|(_, m, v)| same(m) && same(v));
        (same(&grad) && moments_same).then_some(Self {
            param,
            grad,
            moments,
        })
    }

    /// burn's Adam step, one loop over the parameter and its moments.
    fn run<const D: usize>(self, adam: &FusedAdam, lr: LearningRate) -> (Tensor<D>, AdamState<D>) {
        let mut p = owned(self.param);
        let (time, mut m, mut v) = match self.moments {
            Some((time, m, v)) => (time, owned(m), owned(v)),
            None => {
                let shape = p.layout().shape().clone();
                (
                    0,
                    FlexTensor::zeros(shape.clone(), p.dtype()),
                    FlexTensor::zeros(shape, p.dtype()),
                )
            }
        };
        let time = time + 1;
        let t = i32::try_from(time).unwrap_or(i32::MAX);
        let (b1, b2) = (adam.beta_1, adam.beta_2);
        let bias2_sqrt = (1.0 - b2.powi(t)).sqrt();
        let factor = bias2_sqrt / (1.0 - b1.powi(t));
        let eps = adam.epsilon * bias2_sqrt;
        let lr = lr as f32;
        let g = values(&self.grad);
        let (m_s, v_s, p_s) = (
            m.storage_mut::<f32>(),
            v.storage_mut::<f32>(),
            p.storage_mut::<f32>(),
        );
        for (((p, m), v), g) in p_s.iter_mut().zip(m_s).zip(v_s).zip(g.iter()) {
            *m = *m * b1 + *g * (1.0 - b1);
            *v = *v * b2 + (*g * *g) * (1.0 - b2);
            *p -= (*m * factor) / (v.sqrt() + eps) * lr;
        }
        let wrap = |t: FlexTensor| Tensor::<D>::from_primitive::<Flex>(t);
        let momentum = AdaptiveMomentumState::new(time, wrap(m), wrap(v));
        (wrap(p), AdamState::new(momentum))
    }
}

impl Optimizer for FusedAdam {
    type State<const D: usize> = AdamState<D>;

    fn step<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        match self.step_flex(lr, tensor, grad, state) {
            Ok((tensor, state)) => (tensor, Some(state)),
            Err(given) => {
                let (tensor, grad, state) = *given;
                self.fallback.step(lr, tensor, grad, state)
            }
        }
    }

    fn to_device<const D: usize>(state: Self::State<D>, device: &Device) -> Self::State<D> {
        <burn::optim::Adam as Optimizer>::to_device(state, device)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::nn::{Linear, LinearConfig};
    use burn::optim::{GradientsParams, ModuleOptimizer};
    use burn::tensor::TensorData;

    /// A 5 → 3 linear layer with fixed weights, on the CPU under autodiff.
    fn layer(device: &Device) -> Linear {
        let mut layer = LinearConfig::new(5, 3).init(device);
        let w: Vec<f32> = (0..15).map(|i| (i as f32 * 0.37).sin() * 0.4).collect();
        let b: Vec<f32> = (0..3).map(|i| i as f32 * 0.1 - 0.1).collect();
        layer.weight = Param::from_tensor(Tensor::from_data(TensorData::new(w, [5, 3]), device));
        layer.bias = Some(Param::from_tensor(Tensor::from_data(
            TensorData::new(b, [3]),
            device,
        )));
        layer
    }

    /// Steps `from..to` of a fixed regression, each with its own inputs.
    fn train(mut layer: Linear, opt: &mut ModuleOptimizer, from: usize, to: usize) -> Linear {
        let device = layer.weight.device();
        for step in from..to {
            let x: Vec<f32> = (0..20)
                .map(|i| ((i * 7 + step * 3) % 11) as f32 * 0.1 - 0.5)
                .collect();
            let x = Tensor::<2>::from_data(TensorData::new(x, [4, 5]), &device);
            let grads = (layer.forward(x) - 0.3).square().sum().backward();
            let grads = GradientsParams::from_grads(grads, &layer);
            layer = opt.step(0.01, layer, grads);
        }
        layer
    }

    fn weights(layer: &Linear) -> Vec<f32> {
        let mut w = layer.weight.val().into_data().try_to_vec::<f32>().unwrap();
        let b = layer.bias.as_ref().unwrap().val();
        w.extend(b.into_data().try_to_vec::<f32>().unwrap());
        w
    }

    fn assert_close(a: &[f32], b: &[f32], what: &str) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-6,
                "{what}, parameter {i}: {x} against {y}"
            );
        }
    }

    #[test]
    fn steps_as_burns_adam_does() {
        let device = Device::flex().autodiff();
        let start = weights(&layer(&device));
        let mut fused = ModuleOptimizer::from(FusedAdam::default());
        let mut burn = AdamConfig::new().init();
        let a = weights(&train(layer(&device), &mut fused, 0, 30));
        let b = weights(&train(layer(&device), &mut burn, 0, 30));
        assert_close(&a, &b, "30 steps, fused against burn's Adam");
        let moved = a
            .iter()
            .zip(&start)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max);
        assert!(moved > 0.05, "30 steps of 0.01 moved the weights: {moved}");
    }

    #[test]
    fn cpu_tensors_take_the_one_pass_step() {
        let device = Device::flex();
        let p = Tensor::<2>::from_data(
            TensorData::new(vec![0.5f32, -1.0, 2.0, 0.0], [2, 2]),
            &device,
        );
        let g = Tensor::<2>::from_data(
            TensorData::new(vec![0.1f32, 0.2, -0.3, 0.0], [2, 2]),
            &device,
        );
        let adam = FusedAdam::default();
        let fast = |p: &Tensor<2>, s: Option<&AdamState<2>>| {
            adam.step_flex(0.01, p.clone(), g.clone(), s.cloned())
                .ok()
                .expect("the CPU path")
        };
        let (p1, s1) = fast(&p, None);
        let (p2, s2) = fast(&p1, Some(&s1));
        assert_eq!(s2.momentum.time, 2);
        let burn = AdamConfig::new().build();
        let (q1, t1) = burn.step(0.01, p.clone(), g.clone(), None);
        let (q2, _) = burn.step(0.01, q1.clone(), g.clone(), t1);
        let v = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
        assert_close(&v(p1), &v(q1), "first step");
        assert_close(&v(p2.clone()), &v(q2), "second step");
        // The first step moves every parameter with a gradient by about the learning rate.
        let moved: Vec<f32> = v(p2)
            .iter()
            .zip(&v(p))
            .map(|(a, b)| (a - b).abs())
            .collect();
        assert!(
            moved[..3].iter().all(|m| (m - 0.02).abs() < 1e-3),
            "{moved:?}"
        );
        assert_eq!(moved[3], 0.0);
        // Off the CPU path (autodiff tensors): no fast step.
        let ad = device.autodiff();
        let pa = Tensor::<2>::from_data(TensorData::new(vec![0.5f32; 4], [2, 2]), &ad);
        assert!(adam.step_flex(0.01, pa.clone(), pa, None).is_err());
    }

    /// Where the buffer under a plain CPU tensor lies.
    fn address(t: &Tensor<2>) -> usize {
        let cpu = FlexPath::plain(t).expect("a plain CPU tensor");
        cpu.storage::<f32>().as_ptr() as usize
    }

    #[test]
    fn buffers_held_alone_are_stepped_where_they_lie_and_shared_ones_are_not() {
        let device = Device::flex();
        let t = |v: f32| Tensor::<2>::from_data(TensorData::new(vec![v; 6], [2, 3]), &device);
        let adam = FusedAdam::default();
        let (p, state) = adam.step_flex(0.01, t(1.0), t(0.5), None).ok().unwrap();
        let (at_p, at_m, at_v) = (
            address(&p),
            address(&state.momentum.moment_1),
            address(&state.momentum.moment_2),
        );
        let (p, state) = adam.step_flex(0.01, p, t(0.5), Some(state)).ok().unwrap();
        assert_eq!(address(&p), at_p, "the parameter, held alone");
        assert_eq!(address(&state.momentum.moment_1), at_m, "the first moment");
        assert_eq!(address(&state.momentum.moment_2), at_v, "the second moment");
        // A parameter someone else also holds is copied, and that holder's values stay.
        let kept = p.clone();
        let before = kept.clone().into_data().try_to_vec::<f32>().unwrap();
        let (q, _) = adam.step_flex(0.01, p, t(0.5), Some(state)).ok().unwrap();
        assert_ne!(address(&q), address(&kept));
        assert_eq!(kept.into_data().try_to_vec::<f32>().unwrap(), before);
        assert_ne!(q.into_data().try_to_vec::<f32>().unwrap(), before);
    }

    #[test]
    fn the_module_optimizer_hands_over_buffers_held_alone() {
        let device = Device::flex().autodiff();
        let mut opt = ModuleOptimizer::from(FusedAdam::default());
        let layer = train(layer(&device), &mut opt, 0, 2);
        let at = address(&layer.weight.val().inner());
        let layer = train(layer, &mut opt, 2, 4);
        assert_eq!(address(&layer.weight.val().inner()), at);
    }

    #[test]
    fn a_saved_state_resumes_in_burns_adam_and_in_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("opt");
        let device = Device::flex().autodiff();
        let mut straight = ModuleOptimizer::from(FusedAdam::default());
        let whole = weights(&train(layer(&device), &mut straight, 0, 20));

        let mut first = ModuleOptimizer::from(FusedAdam::default());
        let half = train(layer(&device), &mut first, 0, 10);
        first.save(&path).unwrap();
        for resumed in [
            ModuleOptimizer::from(FusedAdam::default())
                .load(&path)
                .unwrap(),
            AdamConfig::new().init().load(&path).unwrap(),
        ] {
            let mut resumed = resumed;
            let rest = weights(&train(half.clone(), &mut resumed, 10, 20));
            assert_close(
                &rest,
                &whole,
                "10 steps, saved, 10 more against 20 straight",
            );
        }
    }
}
