//! A camera for people: the robot's view rendered larger than the policy's frames.

use sacnav_shared::{Config, FrameLayout, LayoutConfig};
use sacnav_sim::Env;
use sacnav_sim::render::{RenderError, Renderer};

/// Largest side of a view for people, pixels.
pub const VIEW_SIDE_MAX: u32 = 1024;

/// Why a view camera could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewCameraError {
    /// The side asked for is out of range.
    #[error("a view side of {0} pixels is outside 16..={VIEW_SIDE_MAX}")]
    Side(u32),
    /// The renderer could not start.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// What the robot sees (RGB and the goal mask) from the pose of an environment's current
/// observation, at a size people can see; the policy's own frames are not touched.
#[derive(Debug)]
pub struct ViewCamera {
    renderer: Renderer,
    layout: FrameLayout,
    body: Vec<u64>,
    floor: Option<(u64, u32)>,
}

/// One rendered view: `width × height × 3` RGB bytes and `width × height` mask bytes (1 on
/// the goal's pixels).
#[derive(Debug, Clone, Copy)]
pub struct ViewImages<'a> {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// RGB, row-major, top row first.
    pub rgb: &'a [u8],
    /// Goal mask.
    pub mask: &'a [u8],
}

impl ViewCamera {
    /// A camera of the policy camera's aspect (`config.layout`) whose longer side is `side`
    /// pixels.
    pub fn new(config: &Config, side: u32) -> Result<Self, ViewCameraError> {
        if !(16..=VIEW_SIDE_MAX).contains(&side) {
            return Err(ViewCameraError::Side(side));
        }
        let (w, h) = config.layout.image_size();
        let long = w.max(h).max(1) as f64;
        let scaled = |s: usize| ((s as f64 * f64::from(side) / long).round() as u32).max(1);
        let view = LayoutConfig {
            width: scaled(w),
            height: scaled(h),
            rgb: true,
            depth: false,
            mask: true,
            lidar: false,
            state: 0,
        };
        let layout = FrameLayout::new(&view).map_err(|_| ViewCameraError::Side(side))?;
        let renderer = Renderer::new(view.width, view.height)?;
        let body = vec![0u64; layout.body_bytes().div_ceil(8)];
        Ok(Self {
            renderer,
            layout,
            body,
            floor: None,
        })
    }

    /// Image width and height.
    pub fn size(&self) -> (usize, usize) {
        self.layout.image_size()
    }

    /// Renders the view of `env`'s current observation; `None` when no episode runs.
    pub fn render(&mut self, env: &Env) -> Result<Option<ViewImages<'_>>, RenderError> {
        let (Some(obs), Some(start), Some((floor, _))) =
            (env.observation(), env.start(), env.floor_and_world())
        else {
            return Ok(None);
        };
        let key = (start.home, start.floor);
        if self.floor != Some(key) {
            self.renderer.set_floor(floor);
            self.floor = Some(key);
        }
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut self.body);
        let body = &mut body[..self.layout.body_bytes()];
        self.renderer
            .render(obs.pose, obs.goal_class, &self.layout, body)?;
        let (width, height) = self.layout.image_size();
        let view = self.layout.body(body);
        let (Some(rgb), Some(mask)) = (view.rgb(), view.mask()) else {
            return Ok(None);
        };
        Ok(Some(ViewImages {
            width,
            height,
            rgb,
            mask,
        }))
    }
}
