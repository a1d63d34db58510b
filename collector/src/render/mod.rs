//! The robot's camera: headless wgpu rendering of RGB, depth and the goal mask, on a GPU or
//! on Mesa's software Vulkan (lavapipe).

mod renderer;
mod scene;

pub use renderer::{RenderError, Renderer, camera_matrices};
pub use scene::{Vertex, floor_triangles};
