//! The robot's camera: headless wgpu rendering of RGB, depth and the goal mask, on a GPU or
//! on Mesa's software Vulkan (lavapipe).

mod image_png;
mod renderer;
mod scene;

pub use image_png::{write_depth_png, write_mask_png, write_rgb_png};
pub use renderer::{RenderError, Renderer, View, camera_matrices};
pub use scene::{Vertex, floor_triangles};
