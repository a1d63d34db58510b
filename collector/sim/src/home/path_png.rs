//! A picture of one episode's path on its floor.

use std::path::Path;

use super::canvas::Canvas;
use super::floor::Floor;
use super::home_png::{HomePngError, write_floor_png};

/// What an episode did, as drawn: its goal, the poses and collisions of each step, a label.
#[derive(Debug, Clone, Copy)]
pub struct EpisodePath<'a> {
    /// Goal class.
    pub goal_class: u32,
    /// Poses (x, y) at every step, start included.
    pub path: &'a [[f32; 2]],
    /// Whether each step collided (one fewer than the poses).
    pub collided: &'a [bool],
    /// Whether it succeeded.
    pub success: bool,
    /// Steps taken.
    pub steps: u32,
}

impl EpisodePath<'_> {
    /// Draws the goal objects outlined in magenta, the start (green square), the path
    /// coloured by time (blue at step 0, red at step `horizon`) and collisions (black
    /// crosses) onto `canvas`, where `to_px` maps world points to pixels and `brush` is the
    /// path's width in pixels.
    pub fn draw(
        &self,
        floor: &Floor,
        canvas: &mut Canvas,
        to_px: &dyn Fn([f32; 2]) -> (isize, isize),
        horizon: usize,
        brush: isize,
    ) {
        let (c, px) = (canvas, to_px);
        let ring = brush.max(1) + 1;
        for o in floor
            .objects
            .iter()
            .filter(|o| o.kind.goal_class() == Some(self.goal_class))
        {
            let (x0, y0) = px([o.min[0], o.max[1]]);
            let (x1, y1) = px([o.max[0], o.min[1]]);
            for k in 1..ring {
                c.outline(x0 - k, y0 - k, x1 + k, y1 + k, [230, 0, 230]);
            }
        }
        let n = horizon.max(2) as f32;
        for (i, w) in self.path.windows(2).enumerate() {
            let t = (i as f32 / (n - 1.0)).min(1.0);
            let col = [(255.0 * t) as u8, 40, (255.0 * (1.0 - t)) as u8];
            c.line(px(w[0]), px(w[1]), brush, col);
        }
        let arm = brush;
        for (i, &hit) in self.collided.iter().enumerate() {
            if let (true, Some(&p)) = (hit, self.path.get(i + 1)) {
                let (x, y) = px(p);
                for d in -arm..=arm {
                    c.put(x + d, y + d, [0, 0, 0]);
                    c.put(x + d, y - d, [0, 0, 0]);
                }
            }
        }
        if let Some(&s) = self.path.first() {
            let (x, y) = px(s);
            let r = brush + 1;
            c.fill(x - r, y - r, x + r, y + r, [0, 200, 0]);
        }
    }
}

/// Draws the floor (rooms, objects), the goal objects outlined in magenta, the start (green
/// square), the path coloured by time (blue early, red late) and collisions (black crosses).
pub fn write_path_png(
    floor: &Floor,
    home: u64,
    result: &EpisodePath<'_>,
    path: &Path,
) -> Result<(), HomePngError> {
    write_floor_png(floor, home, path, |c, px| {
        result.draw(floor, c, px, result.path.len(), 3);
        let label = format!(
            "{} {}",
            if result.success { "success" } else { "failure" },
            result.steps
        );
        c.text(120, 30, &label, 2, [0, 0, 0]);
    })
}
