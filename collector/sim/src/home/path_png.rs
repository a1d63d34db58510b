//! A picture of one episode's path on its floor.

use std::path::Path;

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

/// Draws the floor (rooms, objects), the goal objects outlined in magenta, the start (green
/// square), the path coloured by time (blue early, red late) and collisions (black crosses).
pub fn write_path_png(
    floor: &Floor,
    home: u64,
    result: &EpisodePath<'_>,
    path: &Path,
) -> Result<(), HomePngError> {
    write_floor_png(floor, home, path, |c, px| {
        for o in floor
            .objects
            .iter()
            .filter(|o| o.kind.goal_class() == Some(result.goal_class))
        {
            let (x0, y0) = px([o.min[0], o.max[1]]);
            let (x1, y1) = px([o.max[0], o.min[1]]);
            for k in 1..4 {
                c.outline(x0 - k, y0 - k, x1 + k, y1 + k, [230, 0, 230]);
            }
        }
        let n = result.path.len().max(2) as f32;
        for (i, w) in result.path.windows(2).enumerate() {
            let t = i as f32 / (n - 1.0);
            let col = [(255.0 * t) as u8, 40, (255.0 * (1.0 - t)) as u8];
            let (a, b) = (px(w[0]), px(w[1]));
            let steps = (a.0 - b.0).abs().max((a.1 - b.1).abs()).max(1);
            for s in 0..=steps {
                let x = a.0 + (b.0 - a.0) * s / steps;
                let y = a.1 + (b.1 - a.1) * s / steps;
                c.fill(x - 1, y - 1, x + 1, y + 1, col);
            }
        }
        for (i, &hit) in result.collided.iter().enumerate() {
            if let (true, Some(&p)) = (hit, result.path.get(i + 1)) {
                let (x, y) = px(p);
                for d in -3..=3 {
                    c.put(x + d, y + d, [0, 0, 0]);
                    c.put(x + d, y - d, [0, 0, 0]);
                }
            }
        }
        if let Some(&s) = result.path.first() {
            let (x, y) = px(s);
            c.fill(x - 4, y - 4, x + 4, y + 4, [0, 200, 0]);
        }
        let label = format!(
            "{} {}",
            if result.success { "success" } else { "failure" },
            result.steps
        );
        c.text(120, 30, &label, 2, [0, 0, 0]);
    })
}
