//! Videos of evaluation episodes: each step's frame ([`EpisodeFrame`]) into an animated GIF.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use sacnav_shared::{Config, Modality};
use sacnav_sim::Env;
use sacnav_sim::render::RenderError;

use crate::episode_frame::EpisodeFrame;
use crate::episode_gif::{EpisodeGif, EpisodeGifError};
use crate::episode_run::EpisodeRun;
use crate::metrics::EpisodeResult;
use crate::runner::{EvalError, EvalPolicyName, run_parallel};
use crate::view_camera::{ViewCamera, ViewCameraError};
use sacnav_sim::EpisodeSpec;

/// Longer side of the camera views in a video, pixels (the policy's own frames are 64).
pub const VIDEO_VIEW_SIDE: u32 = 160;
/// How long each step is shown, hundredths of a second.
const STEP_DELAY_CS: u16 = 10;
/// How long the start and the end are shown.
const START_DELAY_CS: u16 = 80;
const END_DELAY_CS: u16 = 250;

/// Why a video could not be made.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeVideoError {
    /// The episode could not run.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The view camera could not start.
    #[error(transparent)]
    Camera(#[from] ViewCameraError),
    /// A view could not be rendered.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The file could not be written.
    #[error("writing {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The GIF could not be encoded.
    #[error("encoding {path}")]
    Gif {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: EpisodeGifError,
    },
}

/// The video of episode `spec` (see [`write_episode_video`]) in `dir`.
pub fn video_name(spec: &EpisodeSpec) -> String {
    format!("episode-{:03}.gif", spec.index)
}

/// Runs episode `spec` with `policy` in `env` (its camera on for a learned policy) and writes
/// its video to `path`: at the start and after every step, the camera view and goal mask of
/// `camera`, the LiDAR scan, the map with the path so far, and the step, reward, return,
/// distance left and collisions, the outcome on the last frame. The episode is the one
/// [`run_episode`](crate::run_episode) runs (the view camera is not the policy's); the file
/// appears complete or not at all.
pub fn write_episode_video(
    env: &mut Env,
    camera: &mut ViewCamera,
    spec: &EpisodeSpec,
    policy: EvalPolicyName,
    config: &Config,
    weights: Option<(&[u8], &[Modality])>,
    path: &Path,
) -> Result<EpisodeResult, EpisodeVideoError> {
    let mut run = EpisodeRun::start(env, spec).map_err(EvalError::from)?;
    let mut agent = policy.agent(spec, config, weights)?;
    agent.begin(env);
    let Some((floor, _)) = env.floor_and_world() else {
        return Ok(run.result(env));
    };
    let frames = EpisodeFrame::new(
        floor,
        spec.home,
        camera.size(),
        config.sim.lidar_range,
        config.sim.eval_steps as usize,
    );
    let partial = path.with_extension("gif.partial");
    let io = |source| EpisodeVideoError::Io {
        path: partial.clone(),
        source,
    };
    let gif_error = |source| EpisodeVideoError::Gif {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(&partial).map_err(io)?;
    let (w, h) = frames.size();
    let mut gif = EpisodeGif::new(BufWriter::new(file), w, h).map_err(gif_error)?;
    let mut draw = |env: &Env, run: &EpisodeRun, delay: u16, outcome: &str| {
        let images = camera.render(env)?;
        let frame = frames.draw(images, env.observation(), run, outcome);
        gif.push(&frame, delay).map_err(gif_error)
    };
    draw(env, &run, START_DELAY_CS, "")?;
    while env.running() {
        let action = agent.act(env);
        if run.step(env, action).is_none() {
            break;
        }
        match (env.running(), run.success()) {
            (true, _) => draw(env, &run, STEP_DELAY_CS, "")?,
            (false, true) => draw(env, &run, END_DELAY_CS, "success")?,
            (false, false) => draw(env, &run, END_DELAY_CS, "failure")?,
        }
    }
    let mut out = gif.finish().map_err(gif_error)?;
    std::io::Write::flush(&mut out).map_err(io)?;
    drop(out);
    std::fs::rename(&partial, path).map_err(|source| EpisodeVideoError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(run.result(env))
}

/// Writes the videos of `specs` ([`write_episode_video`], named by [`video_name`]) into `dir`
/// on `threads` threads, each with its own environment and view camera of
/// [`VIDEO_VIEW_SIDE`]; `weights` as for [`run_episode`](crate::run_episode). Returns each
/// episode's result and file, in episode order.
pub fn write_episode_videos(
    config: &Config,
    policy: EvalPolicyName,
    weights: Option<(&[u8], &[Modality])>,
    specs: &[EpisodeSpec],
    dir: &Path,
    threads: usize,
) -> Result<Vec<(EpisodeResult, PathBuf)>, EpisodeVideoError> {
    std::fs::create_dir_all(dir).map_err(|source| EpisodeVideoError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    run_parallel(
        config,
        weights.is_some(),
        specs,
        threads,
        "videos",
        || Ok(ViewCamera::new(config, VIDEO_VIEW_SIDE)?),
        |camera, env, spec| {
            let path = dir.join(video_name(spec));
            let result = write_episode_video(env, camera, spec, policy, config, weights, &path)?;
            Ok((result, path))
        },
    )
}
