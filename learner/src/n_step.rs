//! n-step Bellman targets over the rows of a batch of crops.

use burn::tensor::Tensor;

use crate::transitions::next_step_features;

/// The soft Bellman targets of `N = B × T` rows looking up to `n` steps ahead inside each
/// crop, all `[N, 1]`:
///
/// ```text
/// y⁽¹⁾ᵢ = rᵢ + γ (1 − doneᵢ) vᵢ
/// y⁽ᵏ⁾ᵢ = rᵢ + γ (1 − doneᵢ) (contᵢ y⁽ᵏ⁻¹⁾ᵢ₊₁ + (1 − contᵢ) vᵢ)
/// ```
///
/// where `vᵢ` is the soft value of row `i`'s next observation (`min Q̄ − α log π` there) and
/// `contᵢ` is 1 where row `i + 1` of the same crop has a target of its own (a real step, not
/// truncated, terminal or followed by one). So `y⁽ⁿ⁾ᵢ = Σₖ γᵏ rᵢ₊ₖ + γᵐ (1 − done) v`, the
/// rewards of the `m ≤ n` steps up to an episode's end, a truncation, the crop's end or the
/// `n`-th, then the value after the last of them. At `n = 1` it is the one-step target.
pub fn n_step_targets(
    reward: Tensor<2>,
    not_done: Tensor<2>,
    cont: Tensor<2>,
    soft: Tensor<2>,
    (gamma, n): (f32, usize),
    (batch, crop_len): (usize, usize),
) -> Tensor<2> {
    let mut y = reward.clone() + not_done.clone() * soft.clone().mul_scalar(gamma);
    for _ in 1..n {
        let ahead = next_step_features(y, batch, crop_len);
        let tail = soft.clone() + cont.clone() * (ahead - soft.clone());
        y = reward.clone() + not_done.clone() * tail.mul_scalar(gamma);
    }
    y
}

#[cfg(test)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    fn column(v: &[f32], device: &Device) -> Tensor<2> {
        Tensor::from_data(TensorData::new(v.to_vec(), [v.len(), 1]), device)
    }

    fn values(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().expect("f32")
    }

    /// The target written as the sum it stands for: rewards up to `m` steps ahead, then the
    /// value after the last of them.
    fn by_sum(
        reward: &[f32],
        not_done: &[f32],
        cont: &[f32],
        soft: &[f32],
        (gamma, n): (f32, usize),
    ) -> Vec<f64> {
        (0..reward.len())
            .map(|i| {
                let (mut sum, mut discount, mut j) = (0.0f64, 1.0f64, i);
                for k in 0..n {
                    sum += discount * f64::from(reward[j]);
                    if not_done[j] == 0.0 {
                        return sum;
                    }
                    discount *= f64::from(gamma);
                    if k + 1 == n || cont[j] == 0.0 {
                        break;
                    }
                    j += 1;
                }
                sum + discount * f64::from(soft[j])
            })
            .collect()
    }

    #[test]
    fn targets_are_the_discounted_rewards_to_the_first_stop_then_the_value() {
        let device = Device::flex();
        // Two crops of 6 steps: the first has a terminal step at 3 and a truncated step
        // at 5 (so step 4 cannot continue past it); the second runs on to its end.
        let reward = [
            0.1, -0.2, 0.3, 1.0, 0.05, 0.4, 0.2, 0.1, -0.1, 0.0, 0.3, 0.6,
        ];
        let not_done = [1., 1., 1., 0., 1., 1., 1., 1., 1., 1., 1., 1.];
        let cont = [1., 1., 1., 0., 0., 0., 1., 1., 1., 1., 1., 0.];
        let soft = [
            0.5, 0.7, -0.3, 9.0, 0.8, 0.0, 1.5, -0.5, 0.25, 0.75, 2.0, 0.0,
        ];
        for n in [1, 2, 3, 5, 8] {
            let got = values(n_step_targets(
                column(&reward, &device),
                column(&not_done, &device),
                column(&cont, &device),
                column(&soft, &device),
                (0.9, n),
                (2, 6),
            ));
            let want = by_sum(&reward, &not_done, &cont, &soft, (0.9, n));
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!(
                    (f64::from(*g) - w).abs() < 1e-5,
                    "n = {n}, row {i}: {g} against {w}"
                );
            }
        }
        // By hand, n = 3: row 0 sees steps 0..=2 and the value after step 2; row 2 stops at
        // the terminal step 3; row 4 bootstraps from its own next observation.
        let y = values(n_step_targets(
            column(&reward, &device),
            column(&not_done, &device),
            column(&cont, &device),
            column(&soft, &device),
            (0.9, 3),
            (2, 6),
        ));
        let row0 = 0.1 - 0.9 * 0.2 + 0.81 * 0.3 + 0.729 * -0.3;
        assert!((y[0] - row0).abs() < 1e-6, "{}", y[0]);
        assert!((y[2] - (0.3 + 0.9 * 1.0)).abs() < 1e-6, "{}", y[2]);
        assert!((y[4] - (0.05 + 0.9 * 0.8)).abs() < 1e-6, "{}", y[4]);
    }

    #[test]
    fn one_step_is_the_plain_bellman_target_bit_for_bit() {
        let device = Device::flex();
        let reward = [0.1, -0.2, 0.3, 1.0];
        let not_done = [1., 1., 0., 1.];
        let soft = [0.37, -1.25, 4.0, 0.1];
        let y = values(n_step_targets(
            column(&reward, &device),
            column(&not_done, &device),
            column(&[1., 1., 0., 0.], &device),
            column(&soft, &device),
            (0.99, 1),
            (1, 4),
        ));
        for i in 0..4 {
            let plain = reward[i] + not_done[i] * (soft[i] * 0.99);
            assert_eq!(y[i].to_bits(), plain.to_bits(), "row {i}");
        }
    }
}
