//! Drawing a home top-down as a PNG: rooms coloured by type, walls, doors, labelled objects.

use std::io::BufWriter;
use std::path::Path;

use super::canvas::Canvas;
use super::floor::{Floor, Home};
use super::floor_map::FloorMap;
use super::geometry::Rect;

/// Pixels per metre.
const SCALE: f32 = 40.0;
/// Margin around each floor, pixels.
const MARGIN: usize = 30;

/// Why a PNG could not be written.
#[derive(Debug, thiserror::Error)]
pub enum HomePngError {
    /// The file could not be created or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The encoder failed.
    #[error("{path}: PNG encoding failed: {message}")]
    Encode {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

fn floor_size(f: &Floor) -> (usize, usize) {
    floor_size_at(f, SCALE, MARGIN)
}

/// The picture size of `f` drawn at `scale` pixels a metre with `margin` pixels around it
/// (and a strip for its title on top).
pub(crate) fn floor_size_at(f: &Floor, scale: f32, margin: usize) -> (usize, usize) {
    (
        (f.footprint.width() * scale).ceil() as usize + 2 * margin,
        (f.footprint.height() * scale).ceil() as usize + 2 * margin + 20,
    )
}

/// Draws every floor of `home` side by side into `path`: rooms filled with their type's
/// floor colour and named, walls black, narrow doors marked red, objects filled with their
/// class colour and labelled (misplaced goal objects marked with `*`).
pub fn write_home_png(home: &Home, path: &Path) -> Result<(), HomePngError> {
    let sizes: Vec<(usize, usize)> = home.floors.iter().map(floor_size).collect();
    let width = sizes.iter().map(|s| s.0).sum::<usize>().max(1);
    let height = sizes.iter().map(|s| s.1).max().unwrap_or(1);
    let mut canvas = Canvas::new(width, height, [255; 3]);
    let mut x_off = 0;
    for (floor, size) in home.floors.iter().zip(&sizes) {
        draw_floor(&mut canvas, floor, x_off, size.1, home.seed, SCALE, MARGIN);
        x_off += size.0;
    }
    save_png(&canvas, path)
}

/// Draws one floor, then `overlay` on top, with a function mapping world (x, y) to pixels.
pub(crate) fn write_floor_png(
    floor: &Floor,
    seed: u64,
    path: &Path,
    overlay: impl FnOnce(&mut Canvas, &dyn Fn([f32; 2]) -> (isize, isize)),
) -> Result<(), HomePngError> {
    let mut map = FloorMap::new(floor, seed, SCALE);
    let to_px = map.to_px();
    overlay(map.canvas_mut(), &to_px);
    save_png(map.canvas(), path)
}

fn save_png(canvas: &Canvas, path: &Path) -> Result<(), HomePngError> {
    let (width, height) = (canvas.width(), canvas.height());
    let io = |source| HomePngError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let enc = |e: png::EncodingError| HomePngError::Encode {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut writer = encoder.write_header().map_err(enc)?;
    writer.write_image_data(canvas.rgb()).map_err(enc)?;
    writer.finish().map_err(enc)
}

/// Draws `floor` at `scale` pixels a metre into `c`, `x_off` pixels from its left edge, in a
/// strip `height` pixels high with `margin` pixels around the floor; below 30 pixels a metre
/// the room names are drawn at half size (below 20 not at all), and neither the objects' names
/// nor the title.
pub(crate) fn draw_floor(
    c: &mut Canvas,
    floor: &Floor,
    x_off: usize,
    height: usize,
    seed: u64,
    scale: f32,
    margin: usize,
) {
    // World y points north; image rows grow downwards.
    let px = |x: f32| (x_off + margin) as isize + (x * scale).round() as isize;
    let py = |y: f32| (height - margin) as isize - (y * scale).round() as isize;
    let big = if scale >= 30.0 { 2 } else { 1 };
    let rect = |c: &mut Canvas, r: &Rect, col: [u8; 3]| {
        c.fill(
            px(r.min[0]),
            py(r.max[1]),
            px(r.max[0]) - 1,
            py(r.min[1]) - 1,
            col,
        )
    };
    for room in &floor.rooms {
        rect(c, &room.rect, room.look.floor_rgb);
    }
    for wall in &floor.walls {
        rect(c, &wall.rect, [0, 0, 0]);
    }
    for door in floor.doors.iter().filter(|d| d.narrow) {
        rect(c, &door.opening(), [220, 0, 0]);
    }
    for room in floor.rooms.iter().filter(|_| scale >= 20.0) {
        let [x, _] = room.rect.center();
        c.text(
            px(x),
            py(room.rect.max[1]) + 6 * big,
            room.kind.name(),
            big,
            [40, 40, 40],
        );
    }
    for o in &floor.objects {
        let fp = o.footprint();
        rect(c, &fp, o.kind.rgb());
        c.outline(
            px(fp.min[0]),
            py(fp.max[1]),
            px(fp.max[0]) - 1,
            py(fp.min[1]) - 1,
            [0, 0, 0],
        );
    }
    if big < 2 {
        return;
    }
    for o in &floor.objects {
        if o.kind.goal_class().is_some() {
            let [x, y] = o.footprint().center();
            let label = if o.misplaced {
                format!("{}*", o.kind.name())
            } else {
                o.kind.name().to_string()
            };
            c.text(px(x) + 1, py(y) + 1, &label, 1, [255, 255, 255]);
            c.text(px(x), py(y), &label, 1, [0, 0, 0]);
        }
    }
    c.text(
        (x_off + margin + 60) as isize,
        12,
        &format!("home {seed} floor {}", floor.index),
        2,
        [0, 0, 0],
    );
}
