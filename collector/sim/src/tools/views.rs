//! `sacnav-sim view`: what the robot sees at a few poses of an episode, and its path.

use std::path::Path;

use sacnav_shared::{Config, FrameHeader, GOAL_CLASSES, Modality};
use serde::Serialize;

use crate::env::Env;
use crate::home::{EpisodePath, HomePngError, write_path_png};
use crate::observation::{EpisodeMode, ResetError};
use crate::policy::{Policy, RoombaPolicy};
use crate::render::{RenderError, write_depth_png, write_mask_png, write_rgb_png};

/// Why the views could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ViewsError {
    /// The layout carries no RGB image.
    #[error("the configured layout has no RGB image to view")]
    NoRgb,
    /// The output directory could not be created.
    #[error("creating {path}")]
    Io {
        /// The directory.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The camera could not start or render.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// No episode could start from the seed.
    #[error(transparent)]
    Reset(#[from] ResetError),
    /// A picture could not be written.
    #[error(transparent)]
    Png(#[from] HomePngError),
}

/// What `sacnav-sim view` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewsSummary {
    /// The episode seed.
    pub seed: u64,
    /// Home seed.
    pub home: u64,
    /// Floor index.
    pub floor: u32,
    /// Goal class name.
    pub goal_class: &'static str,
    /// Poses written.
    pub views: usize,
    /// The output directory.
    pub out: String,
}

/// Runs episode `seed` with the Roomba policy and writes the RGB, depth and goal-mask images
/// of `poses` of its poses, `every` steps apart (`view-NN-rgb.png`, `-depth.png`,
/// `-mask.png`), and the floor with the path (`path.png`) into `out`.
pub fn write_views(
    config: &Config,
    seed: u64,
    poses: usize,
    every: usize,
    out: &Path,
) -> Result<ViewsSummary, ViewsError> {
    let layout = config.layout.clone();
    if layout.range(Modality::Rgb).is_none() {
        return Err(ViewsError::NoRgb);
    }
    std::fs::create_dir_all(out).map_err(|source| ViewsError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let every = every.max(1);
    let mut env = Env::new(config, EpisodeMode::Eval);
    env.enable_camera()?;
    let start = env.reset(seed)?;
    let mut policy = RoombaPolicy::new(seed, &config.sim);
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let (w, h) = layout.image_size();
    let mut path = vec![[start.pose.x, start.pose.y]];
    let mut collided = Vec::new();
    let mut written = 0;
    let mut header = FrameHeader::default();
    for step in 0..poses * every {
        let Some(obs) = env.observation() else { break };
        let action = policy.act(obs);
        let Some(info) = env.step(action) else { break };
        path.push([info.pose.x, info.pose.y]);
        collided.push(info.collision);
        if step % every == 0 && written < poses {
            let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
            env.write_frame(0, 0, &mut header, body)?;
            let v = layout.body(body);
            let name = |kind: &str| out.join(format!("view-{written:02}-{kind}.png"));
            if let Some(rgb) = v.rgb() {
                write_rgb_png(&name("rgb"), w, h, rgb)?;
            }
            if let Some(depth) = v.depth() {
                write_depth_png(&name("depth"), w, h, depth, config.sim.lidar_range)?;
            }
            if let Some(mask) = v.mask() {
                write_mask_png(&name("mask"), w, h, mask)?;
            }
            written += 1;
        }
        if info.done() {
            break;
        }
    }
    if let Some((floor, _)) = env.floor_and_world() {
        let drawn = EpisodePath {
            goal_class: start.goal_class,
            path: &path,
            collided: &collided,
            success: false,
            steps: collided.len() as u32,
        };
        write_path_png(floor, start.home, &drawn, &out.join("path.png"))?;
    }
    Ok(ViewsSummary {
        seed,
        home: start.home,
        floor: start.floor,
        goal_class: GOAL_CLASSES[start.goal_class as usize],
        views: written,
        out: out.display().to_string(),
    })
}
