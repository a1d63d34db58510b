//! Unfolding an input into the patches a convolution without padding reads ("im2col"), done
//! once on the CPU when the input is made.
//!
//! The first convolution of an image or LiDAR trunk reads data, not features: nothing flows
//! back into its input. Unfolded ahead, it becomes one matrix product of `[N·P, C·k…]`
//! patches by `[C·k…, out]` weights, forward and backward, in place of a convolution and its
//! weight gradient, which burn's CPU backend runs several times slower for these sizes.

/// The patches of a convolution without padding: a square `kernel` moved by `stride`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Patches {
    /// Kernel side.
    pub kernel: usize,
    /// Stride.
    pub stride: usize,
}

impl Patches {
    /// Positions along a side of `len` (0 when the kernel does not fit).
    pub fn out_len(&self, len: usize) -> usize {
        if len < self.kernel || self.stride == 0 {
            0
        } else {
            (len - self.kernel) / self.stride + 1
        }
    }

    /// Values per 2-D patch of `channels` planes: `channels · kernel²`.
    pub fn width_2d(&self, channels: usize) -> usize {
        channels * self.kernel * self.kernel
    }

    /// Values per 1-D patch of `channels` channels: `channels · kernel`.
    pub fn width_1d(&self, channels: usize) -> usize {
        channels * self.kernel
    }

    /// Unfolds `n` images of `c` planes `side × side` (`images`: `[n, c, side, side]`) into
    /// `[n · p², c · k²]` rows, `p = out_len(side)`: one row per output position (image, row,
    /// column), its values ordered (plane, kernel row, kernel column), as a convolution
    /// weight `[out, c, k, k]` is. Empty when the kernel does not fit.
    pub fn unfold_2d(&self, images: &[f32], n: usize, c: usize, side: usize) -> Vec<f32> {
        let (k, s, p) = (self.kernel, self.stride, self.out_len(side));
        let width = self.width_2d(c);
        if p == 0 || width == 0 {
            return Vec::new();
        }
        let plane = side * side;
        let mut out = vec![0.0f32; n * p * p * width];
        for (i, rows) in out.chunks_exact_mut(p * p * width).enumerate() {
            let image = &images[i * c * plane..(i + 1) * c * plane];
            for (pos, row) in rows.chunks_exact_mut(width).enumerate() {
                let (py, px) = (pos / p, pos % p);
                let mut j = 0;
                for ch in 0..c {
                    let src = &image[ch * plane..(ch + 1) * plane];
                    for ky in 0..k {
                        let start = (py * s + ky) * side + px * s;
                        row[j..j + k].copy_from_slice(&src[start..start + k]);
                        j += k;
                    }
                }
            }
        }
        out
    }

    /// Unfolds `n` scans of `len` points of `c` values each, point-major (`points`:
    /// `[n, len, c]`, as a frame stores its LiDAR), each value times `scale`, into
    /// `[n · p, c · k]` rows, `p = out_len(len)`: one row per output position, its values
    /// ordered (channel, kernel tap), as a 1-D convolution weight `[out, c, k]` is. Empty
    /// when the kernel does not fit.
    pub fn unfold_1d(
        &self,
        points: &[f32],
        n: usize,
        len: usize,
        c: usize,
        scale: f32,
    ) -> Vec<f32> {
        let scan = |i: usize| points.get(i * len * c..(i + 1) * len * c).unwrap_or(&[]);
        self.unfold_1d_each(scan, n, len, c, scale)
    }

    /// The same, scan `i` read where it lies (`scan(i)`: `[len, c]`, e.g. in its frame).
    ///
    /// # Panics
    /// When a scan holds fewer than `len · c` values.
    pub fn unfold_1d_each<'a>(
        &self,
        scan: impl Fn(usize) -> &'a [f32],
        n: usize,
        len: usize,
        c: usize,
        scale: f32,
    ) -> Vec<f32> {
        let (k, s, p) = (self.kernel, self.stride, self.out_len(len));
        let width = self.width_1d(c);
        if p == 0 || width == 0 {
            return Vec::new();
        }
        let mut out = vec![0.0f32; n * p * width];
        for (i, rows) in out.chunks_exact_mut(p * width).enumerate() {
            let scan = scan(i);
            for (pos, row) in rows.chunks_exact_mut(width).enumerate() {
                for ch in 0..c {
                    for tap in 0..k {
                        row[ch * k + tap] = scan[(pos * s + tap) * c + ch] * scale;
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use burn::nn::conv::{Conv1dConfig, Conv2dConfig};
    use burn::tensor::{Device, Tensor, TensorData};
    use sacnav_shared::SplitMix64;

    use super::*;

    fn values(rng: &mut SplitMix64, n: usize) -> Vec<f32> {
        (0..n).map(|_| rng.unit_f32() * 2.0 - 1.0).collect()
    }

    fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    /// Rows of patches times the convolution's weight, `[out, c, k…]` read as `[out, c·k…]`
    /// and transposed, plus its bias: row-major `[n, positions, out]`.
    fn product(rows: &[f32], width: usize, weight: &[f32], bias: &[f32]) -> Vec<f32> {
        let out = bias.len();
        rows.chunks_exact(width)
            .flat_map(|row| {
                (0..out).map(move |o| {
                    let w = &weight[o * width..(o + 1) * width];
                    bias[o] + row.iter().zip(w).map(|(a, b)| a * b).sum::<f32>()
                })
            })
            .collect()
    }

    #[test]
    fn unfolded_images_times_the_weight_are_the_2d_convolution() {
        let device = Device::flex();
        let mut rng = SplitMix64::new(11);
        let (n, c, side, out) = (3, 5, 16, 4);
        let img = values(&mut rng, n * c * side * side);
        let p = Patches {
            kernel: 3,
            stride: 2,
        };
        let conv = Conv2dConfig::new([c, out], [3, 3])
            .with_stride([2, 2])
            .init(&device);
        let (weight, bias) = (
            to_vec(conv.weight.val()),
            to_vec(conv.bias.as_ref().unwrap().val()),
        );
        let x = Tensor::<4>::from_data(TensorData::new(img.clone(), [n, c, side, side]), &device);
        // [n, out, 7, 7] → [n, 7, 7, out], the rows' order.
        let want = to_vec(conv.forward(x).permute([0, 2, 3, 1]));
        let got = product(
            &p.unfold_2d(&img, n, c, side),
            p.width_2d(c),
            &weight,
            &bias,
        );
        assert_eq!(got.len(), n * 7 * 7 * out);
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn unfolded_scans_times_the_weight_are_the_1d_convolution() {
        let device = Device::flex();
        let mut rng = SplitMix64::new(12);
        let (n, len, c, out, scale) = (2, 222, 3, 8, 0.125);
        let pts = values(&mut rng, n * len * c);
        let p = Patches {
            kernel: 5,
            stride: 3,
        };
        let conv = Conv1dConfig::new(c, out, 5).with_stride(3).init(&device);
        let (weight, bias) = (
            to_vec(conv.weight.val()),
            to_vec(conv.bias.as_ref().unwrap().val()),
        );
        // The convolution reads channels first and scaled: [n, c, len].
        let mut chw = vec![0.0f32; n * c * len];
        for i in 0..n {
            for j in 0..len {
                for ch in 0..c {
                    chw[(i * c + ch) * len + j] = pts[(i * len + j) * c + ch] * scale;
                }
            }
        }
        let x = Tensor::<3>::from_data(TensorData::new(chw, [n, c, len]), &device);
        let want = to_vec(conv.forward(x).swap_dims(1, 2));
        let got = product(
            &p.unfold_1d(&pts, n, len, c, scale),
            p.width_1d(c),
            &weight,
            &bias,
        );
        assert_eq!(got.len(), n * 73 * out);
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn positions_along_a_side() {
        let p = Patches {
            kernel: 3,
            stride: 2,
        };
        assert_eq!((p.out_len(16), p.out_len(3), p.out_len(2)), (7, 1, 0));
        assert!(p.unfold_2d(&[0.0; 8], 2, 1, 2).is_empty());
        assert!(p.unfold_1d(&[0.0; 4], 2, 2, 1, 1.0).is_empty());
        let q = Patches {
            kernel: 5,
            stride: 3,
        };
        assert_eq!(q.out_len(222), 73);
    }

    #[test]
    fn a_2d_patch_holds_the_pixels_under_the_kernel() {
        // Two planes of 4 x 4, values 100·plane + 10·row + column.
        let side = 4;
        let img: Vec<f32> = (0..2)
            .flat_map(|c| {
                (0..side * side).map(move |i| (100 * c + 10 * (i / side) + i % side) as f32)
            })
            .collect();
        let p = Patches {
            kernel: 2,
            stride: 2,
        };
        let rows = p.unfold_2d(&img, 1, 2, side);
        assert_eq!(rows.len(), 4 * 8);
        // Position (1, 0): rows 2..4, columns 0..2 of each plane.
        assert_eq!(
            &rows[2 * 8..3 * 8],
            &[20., 21., 30., 31., 120., 121., 130., 131.]
        );
        // Position (1, 1).
        assert_eq!(
            &rows[3 * 8..4 * 8],
            &[22., 23., 32., 33., 122., 123., 132., 133.]
        );
    }

    #[test]
    fn a_1d_patch_holds_the_scaled_points_under_the_kernel() {
        // 6 points of 2 values, point-major: point j is (j, 10 + j).
        let pts: Vec<f32> = (0..6).flat_map(|j| [j as f32, 10.0 + j as f32]).collect();
        let p = Patches {
            kernel: 3,
            stride: 2,
        };
        let rows = p.unfold_1d(&pts, 1, 6, 2, 0.5);
        assert_eq!(rows.len(), 2 * 6);
        assert_eq!(&rows[..6], &[0.0, 0.5, 1.0, 5.0, 5.5, 6.0]);
        assert_eq!(&rows[6..], &[1.0, 1.5, 2.0, 6.0, 6.5, 7.0]);
    }
}
