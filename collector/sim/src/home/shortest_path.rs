//! The any-angle shortest path from a point to a goal's success region: what SPL divides by.
//!
//! A distance field's Dijkstra over 8-connected cells moves in multiples of 45°, so its
//! lengths run up to 8 % long (a path at 22.5° to the grid). The path here is searched with
//! Lazy Theta* (Nash, Koenig, Tovey 2010) over the same navigation grid: a cell's parent may be
//! any cell it sees, so segments take any angle, and the field, divided by the largest ratio of
//! an 8-connected length to a straight one, guides the search. The waypoints are then pulled
//! taut (a waypoint whose neighbours see each other is dropped).

use std::collections::BinaryHeap;

use super::distance_field::DistanceField;
use super::min_entry::MinEntry;
use super::nav_grid::NavGrid;

/// The largest ratio of an 8-connected grid length to the straight length, `√(4 − 2√2)`
/// (at 22.5°): the field divided by it never exceeds the straight-line lengths it bounds.
const OCTILE_OVER_EUCLID: f32 = 1.082_392_2;

/// A shortest path over a navigation grid: cell-centre waypoints, start first, the last one
/// inside the goal's success region.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPath {
    /// Waypoints (x, y), metres.
    pub waypoints: Vec<[f32; 2]>,
    /// Its length, metres.
    pub length: f32,
}

impl ShortestPath {
    /// The any-angle path from `start` to the success region of `field` (its cells at
    /// distance 0) over `grid`; `None` when `start` is not on a navigable cell connected to
    /// the region.
    pub fn search(grid: &NavGrid, field: &DistanceField, start: [f32; 2]) -> Option<Self> {
        let (sx, sy) = grid.cell_of(start)?;
        let s = sy * grid.width + sx;
        if !grid.navigable[s] || !field.distance.get(s)?.is_finite() {
            return None;
        }
        let w = grid.width;
        let cell = |i: usize| (i % w, i / w);
        let dist = |a: usize, b: usize| {
            let ((ax, ay), (bx, by)) = (cell(a), cell(b));
            (ax as f32 - bx as f32).hypot(ay as f32 - by as f32) * grid.resolution
        };
        let h = |i: usize| field.distance[i] / OCTILE_OVER_EUCLID;
        let n = grid.navigable.len();
        let mut g = vec![f32::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut closed = vec![false; n];
        let mut open = BinaryHeap::new();
        g[s] = 0.0;
        parent[s] = s;
        open.push(MinEntry(h(s), s));
        let goal = loop {
            let MinEntry(f, i) = open.pop()?;
            if closed[i] || f > g[i] + h(i) + 1e-4 {
                continue;
            }
            // Lazy Theta*: the parent was assumed to see this cell; if it does not, take the
            // best closed neighbour instead.
            if !line_of_sight(grid, parent[i], i) {
                let (x, y) = cell(i);
                let best = grid
                    .neighbours(x, y)
                    .map(|(nx, ny, _)| ny * w + nx)
                    .filter(|&j| closed[j])
                    .map(|j| (g[j] + dist(j, i), j))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                let (gi, pi) = best?;
                g[i] = gi;
                parent[i] = pi;
            }
            if field.distance[i] <= 0.0 {
                break i;
            }
            closed[i] = true;
            let (x, y) = cell(i);
            let p = parent[i];
            for (nx, ny, _) in grid.neighbours(x, y) {
                let j = ny * w + nx;
                if closed[j] {
                    continue;
                }
                let through = g[p] + dist(p, j);
                if through < g[j] {
                    g[j] = through;
                    parent[j] = p;
                    open.push(MinEntry(through + h(j), j));
                }
            }
        };
        let mut chain = vec![goal];
        while let Some(&last) = chain.last() {
            let p = parent[last];
            if p == last {
                break;
            }
            chain.push(p);
        }
        chain.reverse();
        // Pull taut: drop every waypoint whose neighbours see each other.
        let mut taut: Vec<usize> = Vec::with_capacity(chain.len());
        for &c in &chain {
            while taut.len() >= 2 && line_of_sight(grid, taut[taut.len() - 2], c) {
                taut.pop();
            }
            taut.push(c);
        }
        let length = taut.windows(2).map(|p| dist(p[0], p[1])).sum();
        let waypoints = taut
            .iter()
            .map(|&i| {
                let (x, y) = cell(i);
                grid.center(x, y)
            })
            .collect();
        Some(Self { waypoints, length })
    }
}

/// Whether the straight segment between the centres of cells `a` and `b` stays on navigable
/// cells: every cell it passes through is navigable, and where it passes exactly through a
/// cell corner, both cells beside the corner are (no squeezing between cells that touch
/// diagonally, as the 8-connected steps do not either).
pub fn line_of_sight(grid: &NavGrid, a: usize, b: usize) -> bool {
    let w = grid.width;
    let nav = |x: i64, y: i64| grid.navigable[y as usize * w + x as usize];
    let (mut x, mut y) = ((a % w) as i64, (a / w) as i64);
    let (x1, y1) = ((b % w) as i64, (b / w) as i64);
    let (dx, dy) = ((x1 - x).abs(), (y1 - y).abs());
    let (sx, sy) = ((x1 - x).signum(), (y1 - y).signum());
    if !nav(x, y) {
        return false;
    }
    // The segment crosses its i-th vertical cell boundary at t = (2i + 1) / (2 dx) and its
    // j-th horizontal one at t = (2j + 1) / (2 dy): compared exactly in integers.
    let (mut i, mut j) = (0i64, 0i64);
    while i < dx || j < dy {
        let tx = (2 * i + 1) * dy;
        let ty = (2 * j + 1) * dx;
        if i < dx && j < dy && tx == ty {
            if !nav(x + sx, y) || !nav(x, y + sy) {
                return false;
            }
            x += sx;
            y += sy;
            i += 1;
            j += 1;
        } else if j >= dy || (i < dx && tx < ty) {
            x += sx;
            i += 1;
        } else {
            y += sy;
            j += 1;
        }
        if !nav(x, y) {
            return false;
        }
    }
    true
}
