//! Geodesic distance to a goal class over the navigation grid.

use std::collections::BinaryHeap;

use super::floor::Floor;
use super::min_entry::MinEntry;
use super::nav_grid::NavGrid;

/// How close (metres, to the bounding box) counts as having reached a goal object.
pub const SUCCESS_DISTANCE: f32 = 1.0;

/// Shortest-path distance (metres) from every navigable cell to the success region of one goal
/// class: navigable cells within [`SUCCESS_DISTANCE`] of the bounding box of any object of the
/// class, with no wall between the cell and the box (a cell behind a wall is not near the
/// object in any useful sense). Unreachable cells hold infinity.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceField {
    /// The goal class.
    pub class: u32,
    /// Per cell, row-major like the grid.
    pub distance: Vec<f32>,
    width: usize,
    origin: [f32; 2],
    resolution: f32,
    height: usize,
}

/// Whether the segment from `a` to `b` passes through the interior of `r` (Liang–Barsky).
fn segment_crosses(a: [f32; 2], b: [f32; 2], r: &super::geometry::Rect) -> bool {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for k in 0..2 {
        if d[k].abs() < 1e-9 {
            if a[k] <= r.min[k] || a[k] >= r.max[k] {
                return false;
            }
        } else {
            let (mut lo, mut hi) = ((r.min[k] - a[k]) / d[k], (r.max[k] - a[k]) / d[k]);
            if lo > hi {
                std::mem::swap(&mut lo, &mut hi);
            }
            t0 = t0.max(lo);
            t1 = t1.min(hi);
            if t0 >= t1 {
                return false;
            }
        }
    }
    true
}

impl DistanceField {
    /// Computes the field of `class` on `floor` (Dijkstra over 8-connected cells).
    pub fn compute(grid: &NavGrid, floor: &Floor, class: u32) -> Self {
        let goals: Vec<_> = floor
            .objects
            .iter()
            .filter(|o| o.kind.goal_class() == Some(class))
            .map(|o| o.footprint())
            .collect();
        let mut sources = Vec::new();
        for y in 0..grid.height {
            for x in 0..grid.width {
                let i = y * grid.width + x;
                let p = grid.center(x, y);
                let near = |g: &super::geometry::Rect| {
                    g.distance_to(p) <= SUCCESS_DISTANCE && {
                        let q = [
                            p[0].clamp(g.min[0], g.max[0]),
                            p[1].clamp(g.min[1], g.max[1]),
                        ];
                        !floor.walls.iter().any(|w| segment_crosses(p, q, &w.rect))
                    }
                };
                if grid.navigable[i] && goals.iter().any(near) {
                    sources.push(i);
                }
            }
        }
        Self::from_sources(grid, class, &sources)
    }

    /// Shortest-path distance from every navigable cell to the nearest of `sources` (cell
    /// indices); `class` only labels the field.
    pub fn from_sources(grid: &NavGrid, class: u32, sources: &[usize]) -> Self {
        let mut distance = vec![f32::INFINITY; grid.width * grid.height];
        let mut heap = BinaryHeap::new();
        for &i in sources {
            if i < distance.len() && grid.navigable[i] {
                distance[i] = 0.0;
                heap.push(MinEntry(0.0, i));
            }
        }
        while let Some(MinEntry(d, i)) = heap.pop() {
            if d > distance[i] {
                continue;
            }
            let (x, y) = (i % grid.width, i / grid.width);
            for (nx, ny, len) in grid.neighbours(x, y) {
                let j = ny * grid.width + nx;
                let nd = d + len;
                if nd < distance[j] {
                    distance[j] = nd;
                    heap.push(MinEntry(nd, j));
                }
            }
        }
        Self {
            class,
            distance,
            width: grid.width,
            height: grid.height,
            origin: grid.origin,
            resolution: grid.resolution,
        }
    }

    /// Geodesic distance from `p` (its cell) to the goal, if `p` is on a navigable cell
    /// connected to it.
    pub fn at(&self, p: [f32; 2]) -> Option<f32> {
        let fx = (p[0] - self.origin[0]) / self.resolution;
        let fy = (p[1] - self.origin[1]) / self.resolution;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (x, y) = (fx as usize, fy as usize);
        if x >= self.width || y >= self.height {
            return None;
        }
        let d = self.distance[y * self.width + x];
        d.is_finite().then_some(d)
    }
}
