//! An RGB picture in memory that the top-down maps, episode pictures and video frames are
//! drawn on: filled and outlined rectangles, lines, text in a built-in 3×5 font, other
//! pictures pasted in.

use super::canvas_font::glyph;

/// An RGB image, 8 bits a channel, row-major with the top row first; drawing outside it is
/// clipped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A `width` × `height` canvas filled with `color`.
    pub fn new(width: usize, height: usize, color: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&color);
        }
        Self { width, height, rgb }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixels, `height × width × 3`.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    /// The colour at (x, y), `None` outside.
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y * self.width + x) * 3;
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }

    /// Sets one pixel.
    pub fn put(&mut self, x: isize, y: isize, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Fills the rectangle with corners (x0, y0) and (x1, y1), both included.
    pub fn fill(&mut self, x0: isize, y0: isize, x1: isize, y1: isize, c: [u8; 3]) {
        let (xa, xb) = (x0.min(x1).max(0), x0.max(x1).min(self.width as isize - 1));
        let (ya, yb) = (y0.min(y1).max(0), y0.max(y1).min(self.height as isize - 1));
        for y in ya..=yb {
            for x in xa..=xb {
                self.put(x, y, c);
            }
        }
    }

    /// Outlines the rectangle with corners (x0, y0) and (x1, y1), one pixel wide.
    pub fn outline(&mut self, x0: isize, y0: isize, x1: isize, y1: isize, c: [u8; 3]) {
        self.fill(x0, y0, x1, y0, c);
        self.fill(x0, y1, x1, y1, c);
        self.fill(x0, y0, x0, y1, c);
        self.fill(x1, y0, x1, y1, c);
    }

    /// A line from `a` to `b`, `width` pixels wide (a square brush).
    pub fn line(&mut self, a: (isize, isize), b: (isize, isize), width: isize, c: [u8; 3]) {
        let steps = (a.0 - b.0).abs().max((a.1 - b.1).abs()).max(1);
        let (r0, r1) = (-(width - 1) / 2, width / 2);
        for s in 0..=steps {
            let x = a.0 + (b.0 - a.0) * s / steps;
            let y = a.1 + (b.1 - a.1) * s / steps;
            self.fill(x + r0, y + r0, x + r1, y + r1, c);
        }
    }

    /// Draws `text` (upper-cased) with the built-in 3×5 font at `scale` pixels per dot,
    /// centred on (cx, cy).
    pub fn text(&mut self, cx: isize, cy: isize, text: &str, scale: isize, c: [u8; 3]) {
        let x0 = cx - Self::text_width(text, scale) / 2;
        self.text_at(x0, cy - 5 * scale / 2, text, scale, c);
    }

    /// Draws `text` (upper-cased) with its top-left corner at (x0, y0).
    pub fn text_at(&mut self, x0: isize, y0: isize, text: &str, scale: isize, c: [u8; 3]) {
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

    /// Width of `text` drawn at `scale`, in pixels.
    pub fn text_width(text: &str, scale: isize) -> isize {
        let n = text.chars().count() as isize;
        (n * 4 * scale - scale).max(0)
    }

    /// Pastes `other` with its top-left corner at (x, y).
    pub fn paste(&mut self, other: &Canvas, x: isize, y: isize) {
        self.paste_rgb(other.width, other.height, &other.rgb, x, y);
    }

    /// Pastes a `width` × `height` RGB image (`height × width × 3` bytes; a shorter buffer
    /// pastes its whole rows) with its top-left corner at (x, y).
    pub fn paste_rgb(&mut self, width: usize, height: usize, rgb: &[u8], x: isize, y: isize) {
        for row in 0..height {
            for col in 0..width {
                let i = (row * width + col) * 3;
                let Some(p) = rgb.get(i..i + 3) else { return };
                self.put(x + col as isize, y + row as isize, [p[0], p[1], p[2]]);
            }
        }
    }
}
