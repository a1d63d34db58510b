//! The navigation grid of a floor: free space eroded by the robot's radius.

use std::collections::VecDeque;

use super::floor::Floor;
use super::geometry::Rect;

/// Robot base radius, metres.
pub const ROBOT_RADIUS: f32 = 0.18;
/// Grid resolution, metres per cell.
pub const GRID_RESOLUTION: f32 = 0.05;
/// Objects lower than this above the floor block the robot's base.
const BASE_HEIGHT: f32 = 0.4;

/// An occupancy grid over a floor's footprint. A cell is *navigable* when the robot's base,
/// centred there, touches neither a wall nor an object.
#[derive(Debug, Clone, PartialEq)]
pub struct NavGrid {
    /// World position of the lower-left corner of cell (0, 0).
    pub origin: [f32; 2],
    /// Metres per cell.
    pub resolution: f32,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Per cell (row-major, y outer): not inside a wall or object, inside the floor.
    pub free: Vec<bool>,
    /// Per cell: navigable for the robot's centre.
    pub navigable: Vec<bool>,
}

impl NavGrid {
    /// The grid of `floor` at [`GRID_RESOLUTION`] for a robot of [`ROBOT_RADIUS`].
    pub fn build(floor: &Floor) -> Self {
        Self::build_with(floor, GRID_RESOLUTION, ROBOT_RADIUS)
    }

    /// The grid of `floor` at `resolution` for a robot of `radius`.
    pub fn build_with(floor: &Floor, resolution: f32, radius: f32) -> Self {
        let bounds = floor.footprint.grown(0.5);
        let width = (bounds.width() / resolution).ceil() as usize;
        let height = (bounds.height() / resolution).ceil() as usize;
        let mut grid = Self {
            origin: bounds.min,
            resolution,
            width,
            height,
            free: vec![false; width * height],
            navigable: vec![false; width * height],
        };
        for room in &floor.rooms {
            grid.fill(&room.rect, true);
        }
        for wall in &floor.walls {
            grid.block(&wall.rect);
        }
        for o in &floor.objects {
            if o.min[2] < BASE_HEIGHT {
                grid.block(&o.footprint());
            }
        }
        grid.erode(radius);
        grid
    }

    /// Sets `free` for every cell whose centre lies in `rect`.
    fn fill(&mut self, rect: &Rect, free: bool) {
        let (x0, y0) = self.cell_floor([rect.min[0], rect.min[1]]);
        let (x1, y1) = self.cell_floor([rect.max[0], rect.max[1]]);
        for y in y0..=y1.min(self.height.saturating_sub(1)) {
            for x in x0..=x1.min(self.width.saturating_sub(1)) {
                if rect.contains(self.center(x, y)) {
                    self.free[y * self.width + x] = free;
                }
            }
        }
    }

    /// Blocks every cell whose square overlaps `rect` (conservatively: an obstacle's edge
    /// always lies inside a blocked cell).
    fn block(&mut self, rect: &Rect) {
        let (x0, y0) = self.cell_floor([rect.min[0], rect.min[1]]);
        let (x1, y1) = self.cell_floor([rect.max[0], rect.max[1]]);
        let r = self.resolution;
        for y in y0..=y1.min(self.height.saturating_sub(1)) {
            for x in x0..=x1.min(self.width.saturating_sub(1)) {
                let [cx, cy] = self.center(x, y);
                let cell = Rect::new(cx - r / 2.0, cy - r / 2.0, cx + r / 2.0, cy + r / 2.0);
                if cell.overlaps(rect, 0.0) {
                    self.free[y * self.width + x] = false;
                }
            }
        }
    }

    fn cell_floor(&self, p: [f32; 2]) -> (usize, usize) {
        let x = ((p[0] - self.origin[0]) / self.resolution).floor().max(0.0) as usize;
        let y = ((p[1] - self.origin[1]) / self.resolution).floor().max(0.0) as usize;
        (x, y)
    }

    /// A cell is navigable when no blocked cell centre is closer than `radius` plus half a
    /// cell diagonal (the farthest an obstacle's edge can lie beyond a blocked cell centre), so
    /// the robot's base is clear of every obstacle at every navigable cell centre.
    fn erode(&mut self, radius: f32) {
        let reach = radius + self.resolution * std::f32::consts::FRAC_1_SQRT_2;
        let r = (reach / self.resolution).ceil() as isize;
        let mut offsets = Vec::new();
        for dy in -r..=r {
            for dx in -r..=r {
                let d = ((dx * dx + dy * dy) as f32).sqrt() * self.resolution;
                if d < reach {
                    offsets.push((dx, dy));
                }
            }
        }
        self.navigable.clone_from(&self.free);
        let (w, h) = (self.width as isize, self.height as isize);
        for y in 0..h {
            for x in 0..w {
                if self.free[(y * w + x) as usize] {
                    continue;
                }
                // Only blocked cells next to free ones can take navigability away.
                let border = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0 && ny >= 0 && nx < w && ny < h && self.free[(ny * w + nx) as usize]
                });
                if !border {
                    continue;
                }
                for &(dx, dy) in &offsets {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx >= 0 && ny >= 0 && nx < w && ny < h {
                        self.navigable[(ny * w + nx) as usize] = false;
                    }
                }
            }
        }
    }

    /// World position of the centre of cell (x, y).
    pub fn center(&self, x: usize, y: usize) -> [f32; 2] {
        [
            self.origin[0] + (x as f32 + 0.5) * self.resolution,
            self.origin[1] + (y as f32 + 0.5) * self.resolution,
        ]
    }

    /// The cell containing `p`, if it lies on the grid.
    pub fn cell_of(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        let fx = (p[0] - self.origin[0]) / self.resolution;
        let fy = (p[1] - self.origin[1]) / self.resolution;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (x, y) = (fx as usize, fy as usize);
        (x < self.width && y < self.height).then_some((x, y))
    }

    /// Whether the robot may stand with its centre at `p`.
    pub fn is_navigable(&self, p: [f32; 2]) -> bool {
        self.cell_of(p)
            .is_some_and(|(x, y)| self.navigable[y * self.width + x])
    }

    /// Navigable cells connected to `start` (8-connected, no corner cutting), as a mask.
    pub fn reachable_from(&self, start: (usize, usize)) -> Vec<bool> {
        let mut seen = vec![false; self.navigable.len()];
        let i0 = start.1 * self.width + start.0;
        if !self.navigable[i0] {
            return seen;
        }
        seen[i0] = true;
        let mut queue = VecDeque::from([start]);
        while let Some((x, y)) = queue.pop_front() {
            for (nx, ny, _) in self.neighbours(x, y) {
                let j = ny * self.width + nx;
                if !seen[j] {
                    seen[j] = true;
                    queue.push_back((nx, ny));
                }
            }
        }
        seen
    }

    /// Navigable 8-neighbours of (x, y) with their step length in metres; diagonal steps need
    /// both side cells navigable.
    pub fn neighbours(&self, x: usize, y: usize) -> impl Iterator<Item = (usize, usize, f32)> + '_ {
        const STEPS: [(isize, isize); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        let (w, h) = (self.width as isize, self.height as isize);
        let nav = move |x: isize, y: isize| {
            x >= 0 && y >= 0 && x < w && y < h && self.navigable[(y * w + x) as usize]
        };
        let (x, y) = (x as isize, y as isize);
        let res = self.resolution;
        STEPS.iter().filter_map(move |&(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            if !nav(nx, ny) || (dx != 0 && dy != 0 && !(nav(x + dx, y) && nav(x, y + dy))) {
                return None;
            }
            let len = if dx != 0 && dy != 0 {
                res * std::f32::consts::SQRT_2
            } else {
                res
            };
            Some((nx as usize, ny as usize, len))
        })
    }

    /// The navigable cell nearest the centre of `rect` that lies inside it.
    fn cell_in(&self, rect: &Rect) -> Option<(usize, usize)> {
        let c = rect.center();
        let mut best: Option<((usize, usize), f32)> = None;
        for y in 0..self.height {
            for x in 0..self.width {
                let p = self.center(x, y);
                if self.navigable[y * self.width + x] && rect.contains(p) {
                    let d = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
                    if best.is_none_or(|(_, bd)| d < bd) {
                        best = Some(((x, y), d));
                    }
                }
            }
        }
        best.map(|(c, _)| c)
    }

    /// The first room (index) that breaks the floor's guarantees: some room without a
    /// navigable cell connected to the largest room, or a goal object that cannot be
    /// approached within 1 m from that region. `None` when all hold.
    pub fn first_unreachable(&self, floor: &Floor) -> Option<usize> {
        let main = floor
            .rooms
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.rect.area().total_cmp(&b.1.rect.area()))
            .map(|(i, _)| i)?;
        let Some(start) = self.cell_in(&floor.rooms[main].rect) else {
            return Some(main);
        };
        let reach = self.reachable_from(start);
        for (i, room) in floor.rooms.iter().enumerate() {
            let inside = room.rect.grown(-0.05);
            let ok = (0..self.height).any(|y| {
                (0..self.width)
                    .any(|x| reach[y * self.width + x] && inside.contains(self.center(x, y)))
            });
            if !ok {
                return Some(i);
            }
        }
        for o in &floor.objects {
            if o.kind.goal_class().is_none() {
                continue;
            }
            let fp = o.footprint();
            let near = fp.grown(super::distance_field::SUCCESS_DISTANCE);
            let (x0, y0) = self.cell_floor(near.min);
            let (x1, y1) = self.cell_floor(near.max);
            let ok = (y0..=y1.min(self.height - 1)).any(|y| {
                (x0..=x1.min(self.width - 1)).any(|x| {
                    reach[y * self.width + x]
                        && fp.distance_to(self.center(x, y))
                            <= super::distance_field::SUCCESS_DISTANCE
                })
            });
            if !ok {
                return Some(o.room);
            }
        }
        None
    }
}
