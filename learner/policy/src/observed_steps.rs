//! Where a batch of observations is read from: the rows of a crop batch (training), or the
//! frames of a collector's lanes where they were rendered (acting).

use sacnav_shared::{CropBatch, FrameHeader, FrameLayout, LIDAR_RAYS, Modality};

/// `N` observed steps, read in place by [`NavInput::from_steps`](crate::NavInput::from_steps):
/// the images and scans of step `i` as the frame layout holds them.
pub trait ObservedSteps: Sync {
    /// Steps, `N`.
    fn steps(&self) -> usize;
    /// Whether every step carries `modality`.
    fn carries(&self, modality: Modality) -> bool;
    /// Step `i`'s frame header.
    fn header(&self, i: usize) -> &FrameHeader;
    /// Whether step `i` holds a frame (a crop's padding does not).
    fn is_valid(&self, i: usize) -> bool;
    /// Step `i`'s RGB image, `H × W × 3` (empty when not carried).
    fn rgb(&self, i: usize) -> &[u8];
    /// Step `i`'s depth image, `H × W` (empty when not carried).
    fn depth(&self, i: usize) -> &[f32];
    /// Step `i`'s goal mask, `H × W` (empty when not carried).
    fn mask(&self, i: usize) -> &[u8];
    /// Step `i`'s LiDAR points, `222 × 3` (empty when not carried).
    fn lidar(&self, i: usize) -> &[f32];
}

/// The `i`-th of the equal pieces of `all` (empty when `all` is).
fn piece<T>(all: &[T], i: usize, per: usize) -> &[T] {
    all.get(i * per..(i + 1) * per).unwrap_or(&[])
}

impl ObservedSteps for CropBatch {
    fn steps(&self) -> usize {
        self.batch() * self.crop_len()
    }

    fn carries(&self, modality: Modality) -> bool {
        match modality {
            Modality::Rgb => !self.rgb.is_empty(),
            Modality::Depth => !self.depth.is_empty(),
            Modality::Mask => !self.mask.is_empty(),
            Modality::Lidar => !self.lidar.is_empty(),
            Modality::State => !self.state.is_empty(),
        }
    }

    fn header(&self, i: usize) -> &FrameHeader {
        &self.headers[i]
    }

    fn is_valid(&self, i: usize) -> bool {
        self.valid[i] == 1
    }

    fn rgb(&self, i: usize) -> &[u8] {
        piece(&self.rgb, i, self.rgb.len() / self.steps().max(1))
    }

    fn depth(&self, i: usize) -> &[f32] {
        piece(&self.depth, i, self.depth.len() / self.steps().max(1))
    }

    fn mask(&self, i: usize) -> &[u8] {
        piece(&self.mask, i, self.mask.len() / self.steps().max(1))
    }

    fn lidar(&self, i: usize) -> &[f32] {
        piece(&self.lidar, i, LIDAR_RAYS * 3)
    }
}

/// The current frames of a collector's lanes, read where they were rendered (the loaned
/// samples): lane `k` is step `k`.
#[derive(Debug, Clone, Copy)]
pub struct LaneFrames<'a> {
    layout: &'a FrameLayout,
    frames: &'a [(&'a FrameHeader, &'a [u8])],
}

impl<'a> LaneFrames<'a> {
    /// The frames (header, body of `layout`) of every lane.
    ///
    /// # Panics
    /// When a body is not exactly [`FrameLayout::body_bytes`] long or not 4-byte aligned
    /// (as [`FrameLayout::body`]).
    pub fn new(layout: &'a FrameLayout, frames: &'a [(&'a FrameHeader, &'a [u8])]) -> Self {
        Self { layout, frames }
    }
}

impl ObservedSteps for LaneFrames<'_> {
    fn steps(&self) -> usize {
        self.frames.len()
    }

    fn carries(&self, modality: Modality) -> bool {
        self.layout.range(modality).is_some()
    }

    fn header(&self, i: usize) -> &FrameHeader {
        self.frames[i].0
    }

    fn is_valid(&self, _: usize) -> bool {
        true
    }

    fn rgb(&self, i: usize) -> &[u8] {
        self.layout.body(self.frames[i].1).rgb().unwrap_or(&[])
    }

    fn depth(&self, i: usize) -> &[f32] {
        self.layout.body(self.frames[i].1).depth().unwrap_or(&[])
    }

    fn mask(&self, i: usize) -> &[u8] {
        self.layout.body(self.frames[i].1).mask().unwrap_or(&[])
    }

    fn lidar(&self, i: usize) -> &[f32] {
        self.layout
            .body(self.frames[i].1)
            .lidar()
            .map_or(&[], bytemuck::cast_slice)
    }
}
