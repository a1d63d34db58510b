//! The one writer of a step's frame: the observation written into a loaned frame buffer, with
//! its header, LiDAR, images (camera on) and checksum.

use sacnav_shared::{FrameFlags, FrameHeader, FrameLayout, frame_checksum};

use super::Env;
use crate::observation::Observation;
use crate::render::RenderError;

impl Env {
    /// Writes the frame of the last step into a frame buffer (the loaned sample): the
    /// observation the action was chosen on, the action, its reward and flags. Images stay
    /// zero unless the camera is on ([`Env::enable_camera`]). False if no step was taken yet.
    pub fn write_frame(
        &mut self,
        collector_id: u32,
        episode_id: u64,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> Result<bool, RenderError> {
        let Some((pose, goal)) = self
            .episode
            .as_ref()
            .and_then(|e| e.last.as_ref())
            .map(|(obs, _)| (obs.pose, obs.goal_class))
        else {
            return Ok(false);
        };
        body.fill(0);
        self.render_view(pose, goal, body)?;
        Ok(self.finish_frame(collector_id, episode_id, header, body))
    }

    /// Writes the current observation (the one the next action will be chosen on) as a frame
    /// would carry it: images (camera on), LiDAR, and in the header the goal, the previous
    /// action and the bump flag. For a policy that reads frames. False if no episode runs.
    pub fn observation_frame(
        &mut self,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> Result<bool, RenderError> {
        let Some((pose, goal)) = self
            .episode
            .as_ref()
            .map(|e| (e.obs.pose, e.obs.goal_class))
        else {
            return Ok(false);
        };
        body.fill(0);
        self.render_view(pose, goal, body)?;
        Ok(self.finish_observation(header, body))
    }

    /// Writes everything of the current observation's frame but the images, which `body`
    /// already holds (rendered from [`Env::observation_view`] into a zeroed body): the LiDAR
    /// scan, and in the header the goal, the previous action and the bump flag. False if no
    /// episode runs.
    pub fn finish_observation(&self, header: &mut FrameHeader, body: &mut [u8]) -> bool {
        let Some(e) = self.episode.as_ref() else {
            return false;
        };
        *header = observation_header(&self.config.layout, &e.obs, body);
        true
    }

    /// Writes everything of the last step's frame but the images, which `body` already holds
    /// (rendered from [`Env::frame_view`] into a zeroed body, e.g. as one view of a batch):
    /// the LiDAR scan, the header and the checksum. False if no step was taken yet.
    pub fn finish_frame(
        &self,
        collector_id: u32,
        episode_id: u64,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> bool {
        let Some((obs, info)) = self.episode.as_ref().and_then(|e| e.last.as_ref()) else {
            return false;
        };
        let mut h = observation_header(&self.config.layout, obs, body);
        h.collector_id = collector_id;
        h.episode_id = episode_id;
        h.step = info.step;
        h.action = info.action;
        h.reward = info.reward;
        if info.step == 0 {
            h.flags |= FrameFlags::EPISODE_START;
        }
        if info.collision {
            h.flags |= FrameFlags::COLLISION;
        }
        if info.success {
            h.flags |= FrameFlags::SUCCESS | FrameFlags::TERMINAL;
        } else if info.truncated {
            h.flags |= FrameFlags::TRUNCATED;
        }
        h.checksum = frame_checksum(&h, body);
        *header = h;
        true
    }
}

/// Writes what `obs` holds besides the images into a frame: its LiDAR scan into `body`, and
/// the returned header's goal, previous action, distance, pose and bump flag.
fn observation_header(layout: &FrameLayout, obs: &Observation, body: &mut [u8]) -> FrameHeader {
    if let Some(lidar) = layout.body_mut(body).lidar_mut() {
        lidar.copy_from_slice(&obs.lidar);
    }
    let mut h = FrameHeader::new(layout);
    h.goal_class = obs.goal_class;
    h.prev_action = obs.prev_action;
    h.geodesic = obs.distance;
    h.pose = [obs.pose.x, obs.pose.y, obs.pose.yaw];
    if obs.collided {
        h.flags |= FrameFlags::BUMPED;
    }
    h
}
