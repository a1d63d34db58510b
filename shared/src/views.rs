//! Typed views of a frame body: bytemuck casts over the layout's ranges, never parsing.

use crate::layout::{FrameLayout, Modality};

/// Read-only typed access to the modalities of one frame body.
#[derive(Debug, Clone, Copy)]
pub struct BodyRef<'a> {
    layout: &'a FrameLayout,
    body: &'a [u8],
}

impl<'a> BodyRef<'a> {
    pub(crate) fn new(layout: &'a FrameLayout, body: &'a [u8]) -> Self {
        assert_eq!(
            body.len(),
            layout.body_bytes(),
            "body length does not match the layout"
        );
        Self { layout, body }
    }

    fn bytes(&self, modality: Modality) -> Option<&'a [u8]> {
        self.layout.range(modality).map(|r| &self.body[r])
    }

    /// RGB pixels, `H × W × 3`.
    pub fn rgb(&self) -> Option<&'a [u8]> {
        self.bytes(Modality::Rgb)
    }

    /// Depth in metres, `H × W` (0.0: no hit).
    pub fn depth(&self) -> Option<&'a [f32]> {
        self.bytes(Modality::Depth).map(bytemuck::cast_slice)
    }

    /// Goal mask, `H × W`, 0 or 1.
    pub fn mask(&self) -> Option<&'a [u8]> {
        self.bytes(Modality::Mask)
    }

    /// LiDAR hit points, 222 × (x, y, z).
    pub fn lidar(&self) -> Option<&'a [[f32; 3]]> {
        self.bytes(Modality::Lidar).map(bytemuck::cast_slice)
    }

    /// The state vector.
    pub fn state(&self) -> Option<&'a [f32]> {
        self.bytes(Modality::State).map(bytemuck::cast_slice)
    }
}

/// Mutable typed access to the modalities of one frame body.
#[derive(Debug)]
pub struct BodyMut<'a> {
    layout: &'a FrameLayout,
    body: &'a mut [u8],
}

impl<'a> BodyMut<'a> {
    pub(crate) fn new(layout: &'a FrameLayout, body: &'a mut [u8]) -> Self {
        assert_eq!(
            body.len(),
            layout.body_bytes(),
            "body length does not match the layout"
        );
        Self { layout, body }
    }

    fn bytes_mut(&mut self, modality: Modality) -> Option<&mut [u8]> {
        let range = self.layout.range(modality)?;
        Some(&mut self.body[range])
    }

    /// RGB pixels, `H × W × 3`.
    pub fn rgb_mut(&mut self) -> Option<&mut [u8]> {
        self.bytes_mut(Modality::Rgb)
    }

    /// Depth in metres, `H × W`.
    pub fn depth_mut(&mut self) -> Option<&mut [f32]> {
        self.bytes_mut(Modality::Depth)
            .map(bytemuck::cast_slice_mut)
    }

    /// Goal mask, `H × W`.
    pub fn mask_mut(&mut self) -> Option<&mut [u8]> {
        self.bytes_mut(Modality::Mask)
    }

    /// LiDAR hit points, 222 × (x, y, z).
    pub fn lidar_mut(&mut self) -> Option<&mut [[f32; 3]]> {
        self.bytes_mut(Modality::Lidar)
            .map(bytemuck::cast_slice_mut)
    }

    /// The state vector.
    pub fn state_mut(&mut self) -> Option<&mut [f32]> {
        self.bytes_mut(Modality::State)
            .map(bytemuck::cast_slice_mut)
    }

    /// The whole body, padding included.
    pub fn raw_mut(&mut self) -> &mut [u8] {
        self.body
    }
}
