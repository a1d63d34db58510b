//! A floor drawn top-down at a chosen scale, with the mapping from world to picture.

use super::canvas::Canvas;
use super::floor::Floor;
use super::home_png::{draw_floor, floor_size_at};

/// Margin around a floor drawn at 30 pixels a metre or more (with its title and labels).
const LABELLED_MARGIN: usize = 30;
/// Margin around a smaller one.
const SMALL_MARGIN: usize = 6;

/// A floor drawn as [`write_home_png`](super::write_home_png) draws it (rooms, walls, narrow
/// doors, objects), at `scale` pixels a metre; below 30 pixels a metre without object names
/// or title, for a video panel.
#[derive(Debug, Clone)]
pub struct FloorMap {
    canvas: Canvas,
    scale: f32,
    margin: usize,
}

impl FloorMap {
    /// Draws `floor` of home `seed` at `scale` pixels a metre.
    pub fn new(floor: &Floor, seed: u64, scale: f32) -> Self {
        let labelled = scale >= 30.0;
        let margin = if labelled {
            LABELLED_MARGIN
        } else {
            SMALL_MARGIN
        };
        let (width, mut height) = floor_size_at(floor, scale, margin);
        if !labelled {
            height -= 20;
        }
        let mut canvas = Canvas::new(width, height, [255; 3]);
        draw_floor(&mut canvas, floor, 0, height, seed, scale, margin);
        Self {
            canvas,
            scale,
            margin,
        }
    }

    /// Draws `floor` as large as fits in `width` × `height` pixels (at most 40 pixels a metre).
    pub fn fitted(floor: &Floor, seed: u64, width: usize, height: usize) -> Self {
        let room = |pixels: usize, metres: f32| {
            (pixels.saturating_sub(2 * SMALL_MARGIN) as f32 / metres.max(0.1)).floor()
        };
        let scale = room(width, floor.footprint.width())
            .min(room(height, floor.footprint.height()))
            .clamp(1.0, 29.0);
        Self::new(floor, seed, scale)
    }

    /// The picture.
    pub fn canvas(&self) -> &Canvas {
        &self.canvas
    }

    /// The picture, to draw on.
    pub fn canvas_mut(&mut self) -> &mut Canvas {
        &mut self.canvas
    }

    /// Pixels a metre.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The pixel of world point (x, y), world y pointing up the picture.
    pub fn to_px(&self) -> impl Fn([f32; 2]) -> (isize, isize) + use<> {
        let (scale, margin, height) = (self.scale, self.margin, self.canvas.height());
        move |p: [f32; 2]| {
            (
                margin as isize + (p[0] * scale).round() as isize,
                (height - margin) as isize - (p[1] * scale).round() as isize,
            )
        }
    }
}
