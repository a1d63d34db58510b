//! Axis-aligned rectangles of a floor plan (metres, x east, y north).

use serde::Serialize;

/// An axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rect {
    /// Lower-left corner.
    pub min: [f32; 2],
    /// Upper-right corner.
    pub max: [f32; 2],
}

impl Rect {
    /// The rectangle spanning two corners.
    pub fn new(x0: f32, y0: f32, x1: f32, y1: f32) -> Self {
        Self {
            min: [x0.min(x1), y0.min(y1)],
            max: [x0.max(x1), y0.max(y1)],
        }
    }

    /// Extent along x.
    pub fn width(&self) -> f32 {
        self.max[0] - self.min[0]
    }

    /// Extent along y.
    pub fn height(&self) -> f32 {
        self.max[1] - self.min[1]
    }

    /// Area.
    pub fn area(&self) -> f32 {
        self.width() * self.height()
    }

    /// Centre point.
    pub fn center(&self) -> [f32; 2] {
        [
            (self.min[0] + self.max[0]) * 0.5,
            (self.min[1] + self.max[1]) * 0.5,
        ]
    }

    /// Whether `p` lies inside (borders included).
    pub fn contains(&self, p: [f32; 2]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }

    /// Whether the interiors overlap once `self` is grown by `margin` on every side.
    pub fn overlaps(&self, other: &Rect, margin: f32) -> bool {
        self.min[0] - margin < other.max[0]
            && other.min[0] < self.max[0] + margin
            && self.min[1] - margin < other.max[1]
            && other.min[1] < self.max[1] + margin
    }

    /// Whether `other` lies entirely inside `self`.
    pub fn encloses(&self, other: &Rect) -> bool {
        other.min[0] >= self.min[0]
            && other.max[0] <= self.max[0]
            && other.min[1] >= self.min[1]
            && other.max[1] <= self.max[1]
    }

    /// The rectangle grown by `m` on every side (shrunk for negative `m`).
    pub fn grown(&self, m: f32) -> Rect {
        Rect {
            min: [self.min[0] - m, self.min[1] - m],
            max: [self.max[0] + m, self.max[1] + m],
        }
    }

    /// Euclidean distance from `p` to the rectangle (0 inside).
    pub fn distance_to(&self, p: [f32; 2]) -> f32 {
        let dx = (self.min[0] - p[0]).max(p[0] - self.max[0]).max(0.0);
        let dy = (self.min[1] - p[1]).max(p[1] - self.max[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
}
