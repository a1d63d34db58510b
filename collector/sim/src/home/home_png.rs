//! Drawing a home top-down as a PNG: rooms coloured by type, walls, doors, labelled objects.

use std::io::BufWriter;
use std::path::Path;

use super::floor::{Floor, Home};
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

pub(crate) struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    pub(crate) fn put(&mut self, x: isize, y: isize, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    pub(crate) fn fill(&mut self, x0: isize, y0: isize, x1: isize, y1: isize, c: [u8; 3]) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.put(x, y, c);
            }
        }
    }

    pub(crate) fn outline(&mut self, x0: isize, y0: isize, x1: isize, y1: isize, c: [u8; 3]) {
        self.fill(x0, y0, x1, y0, c);
        self.fill(x0, y1, x1, y1, c);
        self.fill(x0, y0, x0, y1, c);
        self.fill(x1, y0, x1, y1, c);
    }

    /// Draws `text` (upper-cased) with the built-in 3×5 font at `scale` pixels per dot,
    /// centred on (cx, cy).
    pub(crate) fn text(&mut self, cx: isize, cy: isize, text: &str, scale: isize, c: [u8; 3]) {
        let n = text.chars().count() as isize;
        let x0 = cx - (n * 4 * scale - scale) / 2;
        let y0 = cy - 5 * scale / 2;
        for (k, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            for (row, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits & (0b100 >> col) != 0 {
                        let x = x0 + (k as isize * 4 + col) * scale;
                        let y = y0 + row as isize * scale;
                        self.fill(x, y, x + scale - 1, y + scale - 1, c);
                    }
                }
            }
        }
    }
}

/// A 3×5 glyph: five rows, three bits each (most significant bit on the left).
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [6, 1, 2, 4, 7],
        '3' => [6, 1, 2, 1, 6],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 6, 1, 6],
        '6' => [3, 4, 7, 5, 7],
        '7' => [7, 1, 2, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 6],
        '_' => [0, 0, 0, 0, 7],
        '.' => [0, 0, 0, 0, 2],
        '*' => [0, 5, 2, 5, 0],
        _ => [0; 5],
    }
}

fn floor_size(f: &Floor) -> (usize, usize) {
    (
        (f.footprint.width() * SCALE).ceil() as usize + 2 * MARGIN,
        (f.footprint.height() * SCALE).ceil() as usize + 2 * MARGIN + 20,
    )
}

/// Draws every floor of `home` side by side into `path`: rooms filled with their type's
/// floor colour and named, walls black, narrow doors marked red, objects filled with their
/// class colour and labelled (misplaced goal objects marked with `*`).
pub fn write_home_png(home: &Home, path: &Path) -> Result<(), HomePngError> {
    let sizes: Vec<(usize, usize)> = home.floors.iter().map(floor_size).collect();
    let width = sizes.iter().map(|s| s.0).sum::<usize>().max(1);
    let height = sizes.iter().map(|s| s.1).max().unwrap_or(1);
    let mut canvas = Canvas {
        width,
        height,
        rgb: vec![255; width * height * 3],
    };
    let mut x_off = 0;
    for (floor, size) in home.floors.iter().zip(&sizes) {
        draw_floor(&mut canvas, floor, x_off, size.1, home.seed);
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
    let (width, height) = floor_size(floor);
    let mut canvas = Canvas {
        width,
        height,
        rgb: vec![255; width * height * 3],
    };
    draw_floor(&mut canvas, floor, 0, height, seed);
    let to_px = |p: [f32; 2]| {
        (
            MARGIN as isize + (p[0] * SCALE).round() as isize,
            (height - MARGIN) as isize - (p[1] * SCALE).round() as isize,
        )
    };
    overlay(&mut canvas, &to_px);
    save_png(&canvas, path)
}

fn save_png(canvas: &Canvas, path: &Path) -> Result<(), HomePngError> {
    let (width, height) = (canvas.width, canvas.height);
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
    writer.write_image_data(&canvas.rgb).map_err(enc)?;
    writer.finish().map_err(enc)
}

fn draw_floor(c: &mut Canvas, floor: &Floor, x_off: usize, height: usize, seed: u64) {
    // World y points north; image rows grow downwards.
    let px = |x: f32| (x_off + MARGIN) as isize + (x * SCALE).round() as isize;
    let py = |y: f32| (height - MARGIN) as isize - (y * SCALE).round() as isize;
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
    for room in &floor.rooms {
        let [x, _] = room.rect.center();
        c.text(
            px(x),
            py(room.rect.max[1]) + 12,
            room.kind.name(),
            2,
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
        (x_off + MARGIN + 60) as isize,
        12,
        &format!("home {seed} floor {}", floor.index),
        2,
        [0, 0, 0],
    );
}
