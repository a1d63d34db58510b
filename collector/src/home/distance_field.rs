//! Geodesic distance to a goal class over the navigation grid.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::floor::Floor;
use super::nav_grid::NavGrid;

/// How close (metres, to the bounding box) counts as having reached a goal object.
pub const SUCCESS_DISTANCE: f32 = 1.0;

/// Shortest-path distance (metres) from every navigable cell to the success region of one goal
/// class: navigable cells within [`SUCCESS_DISTANCE`] of the bounding box of any object of the
/// class. Unreachable cells hold infinity.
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

#[derive(PartialEq)]
struct Entry(f32, usize);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // A min-heap on distance.
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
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
        let mut distance = vec![f32::INFINITY; grid.width * grid.height];
        let mut heap = BinaryHeap::new();
        for y in 0..grid.height {
            for x in 0..grid.width {
                let i = y * grid.width + x;
                let p = grid.center(x, y);
                if grid.navigable[i] && goals.iter().any(|g| g.distance_to(p) <= SUCCESS_DISTANCE) {
                    distance[i] = 0.0;
                    heap.push(Entry(0.0, i));
                }
            }
        }
        while let Some(Entry(d, i)) = heap.pop() {
            if d > distance[i] {
                continue;
            }
            let (x, y) = (i % grid.width, i / grid.width);
            for (nx, ny, len) in grid.neighbours(x, y) {
                let j = ny * grid.width + nx;
                let nd = d + len;
                if nd < distance[j] {
                    distance[j] = nd;
                    heap.push(Entry(nd, j));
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
