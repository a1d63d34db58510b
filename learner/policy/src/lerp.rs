//! `(1 − τ)·a + τ·b` of two tensors of one shape, in one pass on burn's CPU backend.

use burn::backend::Flex;
use burn::tensor::Tensor;

use crate::flex_path::{FlexPath, owned, values};

/// `(1 − τ)·a + τ·b`, elementwise, for `a` and `b` of the same shape (the Polyak step of a
/// target network is `lerp(target, online, τ)`). Plain CPU tensors take one loop, written
/// into `a`'s buffer when `a` is held alone; other tensors (autodiff, other backends) take
/// burn's operations, with the same arithmetic: `τ = 1` gives `b` and `τ = 0` gives `a`
/// exactly.
///
/// ```
/// use burn::tensor::{Device, Tensor};
///
/// let device = Device::flex();
/// let a = Tensor::<1>::from_floats([0.0, 2.0], &device);
/// let b = Tensor::<1>::from_floats([1.0, 4.0], &device);
/// let mixed = sacnav_policy::lerp(a, &b, 0.25).into_data().try_to_vec::<f32>().unwrap();
/// assert_eq!(mixed, vec![0.25, 2.5]);
/// ```
pub fn lerp<const D: usize>(a: Tensor<D>, b: &Tensor<D>, tau: f32) -> Tensor<D> {
    match lerp_flex(a, b, tau) {
        Ok(mixed) => mixed,
        Err(a) => a.mul_scalar(1.0 - tau) + b.clone().mul_scalar(tau),
    }
}

/// The one loop on plain CPU tensors; `a` back for any other pair.
fn lerp_flex<const D: usize>(
    a: Tensor<D>,
    b: &Tensor<D>,
    tau: f32,
) -> Result<Tensor<D>, Box<Tensor<D>>> {
    let (Some(x), Some(y)) = (FlexPath::plain(&a), FlexPath::plain(b)) else {
        return Err(Box::new(a));
    };
    if x.layout().shape() != y.layout().shape() {
        return Err(Box::new(a));
    }
    // `a`'s own handle goes first, so that a buffer it held alone is written in place.
    drop(a);
    let mut x = owned(x);
    let y = values(&y);
    for (x, y) in x.storage_mut::<f32>().iter_mut().zip(y.iter()) {
        *x = *x * (1.0 - tau) + *y * tau;
    }
    Ok(Tensor::from_primitive::<Flex>(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn data(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn mixes_as_burns_operations_do_on_and_off_the_cpu_path() {
        let device = Device::flex();
        let a: Vec<f32> = (0..12).map(|i| (i as f32 * 0.7).sin()).collect();
        let b: Vec<f32> = (0..12).map(|i| (i as f32 * 0.3).cos()).collect();
        let t = |v: &Vec<f32>| Tensor::<2>::from_data(TensorData::new(v.clone(), [3, 4]), &device);
        for tau in [0.0, 0.005, 0.5, 1.0] {
            let fast = data(lerp(t(&a), &t(&b), tau));
            let burn = data(t(&a).mul_scalar(1.0 - tau) + t(&b).mul_scalar(tau));
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&burn), "tau {tau}");
        }
        assert_eq!(data(lerp(t(&a), &t(&b), 1.0)), b);
        assert_eq!(data(lerp(t(&a), &t(&b), 0.0)), a);
        // A shared `a` is copied, not written through.
        let shared = t(&a);
        let _ = lerp(shared.clone(), &t(&b), 0.5);
        assert_eq!(data(shared), a);
        // Plain CPU tensors take the loop; tensors under autodiff do not.
        assert!(lerp_flex(t(&a), &t(&b), 0.5).is_ok());
        // Under autodiff: burn's operations.
        let ad = device.autodiff();
        let x = Tensor::<2>::from_data(TensorData::new(a.clone(), [3, 4]), &ad);
        let y = Tensor::<2>::from_data(TensorData::new(b.clone(), [3, 4]), &ad);
        assert!(lerp_flex(x.clone(), &y, 0.5).is_err());
        let mixed = data(lerp(x, &y, 0.5));
        let want: Vec<f32> = a.iter().zip(&b).map(|(a, b)| a * 0.5 + b * 0.5).collect();
        assert_eq!(mixed, want);
    }
}
