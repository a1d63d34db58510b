//! Which input row each tap of each output position of a convolution without padding reads:
//! the table behind [`TapConv`](crate::TapConv).

use crate::patches::Patches;

/// For a convolution without padding over the `sources` positions of a channels-last map
/// (`[N, sources, C]`, a 2-D map row-major), the input position of every tap of every output
/// position, output-position major: `rows[p · taps + k]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TapIndex {
    sources: usize,
    taps: usize,
    rows: Vec<u32>,
}

impl TapIndex {
    /// A 1-D convolution of `patches` over `len` positions: taps in kernel order.
    pub fn conv_1d(patches: Patches, len: usize) -> Self {
        let (k, s) = (patches.kernel, patches.stride);
        let rows = (0..patches.out_len(len))
            .flat_map(|o| (0..k).map(move |t| (o * s + t) as u32))
            .collect();
        Self {
            sources: len,
            taps: k,
            rows,
        }
    }

    /// A square 2-D convolution of `patches` over a `side × side` map: output positions row
    /// by row, taps (kernel row, kernel column) in order.
    pub fn conv_2d(patches: Patches, side: usize) -> Self {
        let (k, s, p) = (patches.kernel, patches.stride, patches.out_len(side));
        let mut rows = Vec::with_capacity(p * p * k * k);
        for oy in 0..p {
            for ox in 0..p {
                for ky in 0..k {
                    for kx in 0..k {
                        rows.push(((oy * s + ky) * side + ox * s + kx) as u32);
                    }
                }
            }
        }
        Self {
            sources: side * side,
            taps: k * k,
            rows,
        }
    }

    /// Input positions of the map.
    pub fn sources(&self) -> usize {
        self.sources
    }

    /// Taps per output position.
    pub fn taps(&self) -> usize {
        self.taps
    }

    /// Output positions.
    pub fn positions(&self) -> usize {
        self.rows.len().checked_div(self.taps).unwrap_or(0)
    }

    /// The input position of every (output position, tap), output-position major.
    pub fn rows(&self) -> &[u32] {
        &self.rows
    }

    /// `x` of `n` maps `[n, sources, c]` → `[n, positions · taps, c]`.
    pub fn gather(&self, x: &[f32], n: usize, c: usize) -> Vec<f32> {
        use rayon::prelude::*;
        let (src, dst) = (self.sources * c, self.rows.len() * c);
        let mut out = vec![0.0f32; n * dst];
        if dst == 0 {
            return out;
        }
        out.par_chunks_exact_mut(dst)
            .zip(x.par_chunks_exact(src))
            .for_each(|(out, map)| {
                for (row, &from) in out.chunks_exact_mut(c).zip(&self.rows) {
                    let from = from as usize * c;
                    row.copy_from_slice(&map[from..from + c]);
                }
            });
        out
    }

    /// The adjoint of [`TapIndex::gather`]: `g` `[n, positions · taps, c]` summed back onto
    /// `[n, sources, c]`.
    pub fn scatter(&self, g: &[f32], n: usize, c: usize) -> Vec<f32> {
        use rayon::prelude::*;
        let (src, dst) = (self.sources * c, self.rows.len() * c);
        let mut out = vec![0.0f32; n * src];
        if dst == 0 || src == 0 {
            return out;
        }
        out.par_chunks_exact_mut(src)
            .zip(g.par_chunks_exact(dst))
            .for_each(|(map, g)| {
                for (row, &to) in g.chunks_exact(c).zip(&self.rows) {
                    let to = to as usize * c;
                    for (m, v) in map[to..to + c].iter_mut().zip(row) {
                        *m += v;
                    }
                }
            });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_list_every_window() {
        let one = TapIndex::conv_1d(
            Patches {
                kernel: 3,
                stride: 2,
            },
            7,
        );
        assert_eq!(one.rows(), &[0, 1, 2, 2, 3, 4, 4, 5, 6]);
        assert_eq!((one.positions(), one.taps(), one.sources()), (3, 3, 7));
        let two = TapIndex::conv_2d(
            Patches {
                kernel: 2,
                stride: 1,
            },
            3,
        );
        assert_eq!(two.positions(), 4);
        assert_eq!(&two.rows()[..8], &[0, 1, 3, 4, 1, 2, 4, 5]);
        let none = TapIndex::conv_1d(
            Patches {
                kernel: 5,
                stride: 1,
            },
            3,
        );
        assert_eq!((none.positions(), none.rows().len()), (0, 0));
    }

    #[test]
    fn scatter_is_the_adjoint_of_gather() {
        // <gather(x), g> = <x, scatter(g)> for any x and g.
        let index = TapIndex::conv_2d(
            Patches {
                kernel: 3,
                stride: 2,
            },
            7,
        );
        let (n, c) = (2, 3);
        let x: Vec<f32> = (0..n * index.sources() * c)
            .map(|i| ((i * 37) % 11) as f32 - 5.0)
            .collect();
        let g: Vec<f32> = (0..n * index.rows().len() * c)
            .map(|i| ((i * 13) % 7) as f32 - 3.0)
            .collect();
        let gx = index.gather(&x, n, c);
        let sg = index.scatter(&g, n, c);
        let lhs: f32 = gx.iter().zip(&g).map(|(a, b)| a * b).sum();
        let rhs: f32 = x.iter().zip(&sg).map(|(a, b)| a * b).sum();
        assert_eq!(lhs, rhs);
        assert_ne!(lhs, 0.0);
    }
}
