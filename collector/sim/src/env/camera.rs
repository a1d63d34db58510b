//! The environment's camera: its renderer (own or shared by a batch) and rendering views.

use std::sync::{Arc, Mutex, MutexGuard};

use super::Env;
use crate::render::{RenderError, Renderer, View};
use crate::world::Pose2;

/// The renderer of an environment (its own, or one shared by the environments of a batch),
/// the floor slot it draws this environment's floor from, and the floor that slot holds.
pub(super) struct Camera {
    pub(super) renderer: Arc<Mutex<Renderer>>,
    pub(super) slot: usize,
    pub(super) floor: Option<(u64, u32)>,
}

impl Env {
    /// Turns the camera on: frames get rendered RGB, depth and goal mask. What happens in an
    /// episode (poses, rewards, success) is the same with the camera on or off.
    pub fn enable_camera(&mut self) -> Result<(), RenderError> {
        let (w, h) = self.config.layout.image_size();
        let renderer = Renderer::new(w as u32, h as u32)?;
        self.share_camera(Arc::new(Mutex::new(renderer)), 0);
        Ok(())
    }

    /// Turns the camera on with a renderer shared by several environments (a batch), this one
    /// drawing its floor from floor slot `slot` of it: each environment needs its own slot.
    pub fn share_camera(&mut self, renderer: Arc<Mutex<Renderer>>, slot: usize) {
        self.camera = Some(Camera {
            renderer,
            slot,
            floor: None,
        });
    }

    /// Whether the camera is on.
    pub fn camera_enabled(&self) -> bool {
        self.camera.is_some()
    }

    /// Makes the renderer hold the current floor.
    pub(super) fn sync_camera(&mut self) {
        let (Some(cam), Some(e)) = (self.camera.as_mut(), self.episode.as_ref()) else {
            return;
        };
        let key = (e.start.home, e.start.floor);
        if cam.floor != Some(key) {
            lock(&cam.renderer).set_floor_slot(cam.slot, &e.sim.floor);
            cam.floor = Some(key);
        }
    }

    /// The camera view of the frame [`Env::write_frame`] would write now (the observation of
    /// the last step), with this environment's floor loaded into its slot; `None` when the
    /// camera is off or no step was taken. For rendering several environments in one batch.
    pub fn frame_view(&mut self) -> Option<View> {
        self.sync_camera();
        let slot = self.camera.as_ref()?.slot;
        let (obs, _) = self.episode.as_ref()?.last.as_ref()?;
        Some(View {
            pose: obs.pose,
            goal_class: obs.goal_class,
            slot,
        })
    }

    /// The camera view of the current observation (the one the next action is chosen on),
    /// with this environment's floor loaded into its slot; `None` when the camera is off or no
    /// episode runs. For rendering several environments' observations in one batch, then
    /// [`Env::finish_observation`].
    pub fn observation_view(&mut self) -> Option<View> {
        self.sync_camera();
        let slot = self.camera.as_ref()?.slot;
        let obs = &self.episode.as_ref()?.obs;
        Some(View {
            pose: obs.pose,
            goal_class: obs.goal_class,
            slot,
        })
    }

    /// Renders the camera's view from `pose`, with the mask of `goal_class`, straight into
    /// `body` (one readback per image), the camera holding the current floor; nothing when the
    /// camera is off.
    pub(super) fn render_view(
        &mut self,
        pose: Pose2,
        goal_class: u32,
        body: &mut [u8],
    ) -> Result<(), RenderError> {
        self.sync_camera();
        let Some(cam) = self.camera.as_ref() else {
            return Ok(());
        };
        let view = View {
            pose,
            goal_class,
            slot: cam.slot,
        };
        lock(&cam.renderer).render_batch(&[view], &self.config.layout, &mut [body])
    }
}

/// The renderer, also when another environment of the batch panicked while holding it (the
/// renderer keeps no state between renders that a panic could leave half-changed).
fn lock(renderer: &Mutex<Renderer>) -> MutexGuard<'_, Renderer> {
    renderer
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}
