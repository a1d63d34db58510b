//! The collector process's loop: step the source, publish each frame, keep the rate and the
//! limits, report what was published.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use sacnav_shared::{
    Config, FrameHeader, RunDir, RunIpc, RunIpcError, SampleRateLimit, SyntheticSource,
};
use serde::Serialize;

use crate::frame_source::{FrameSource, PolicyKind, SourceError};
use crate::sample_pace::{SamplePace, SamplePaceError};
use crate::sim_batch::SimBatch;
use sacnav_shared::WeightsSubscribeError;
use sacnav_shared::{FramePublisher, FrameSample, PublishError};

/// Where a collector's frames come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    /// Deterministic synthetic frames.
    Synthetic,
    /// The simulator with a policy, the camera on or off.
    Sim {
        /// The policy.
        policy: PolicyKind,
        /// Whether frames carry rendered images.
        camera: bool,
    },
}

/// How a collector runs.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectOptions {
    /// Where frames come from.
    pub source: SourceKind,
    /// Environments stepped together (the simulator only); environment k publishes as
    /// collector `id + k`.
    pub envs: u32,
    /// The first collector id.
    pub id: u32,
    /// Steps per second (0: as fast as possible).
    pub rate: f64,
    /// Stop after this many steps (0: no limit).
    pub frames: u64,
    /// Stop after this many seconds (0: no limit).
    pub seconds: f64,
    /// Id of the first episode.
    pub first_episode: u64,
}

/// Why a collector stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    /// A rate or limit is out of range.
    #[error("{0}")]
    Options(String),
    /// The replay of this run directory uses another frame layout.
    #[error(
        "frame layout mismatch: the replay in {dir} uses {theirs}, this collector's config gives {ours}"
    )]
    LayoutMismatch {
        /// The run directory.
        dir: String,
        /// The replay's layout.
        theirs: String,
        /// This collector's.
        ours: String,
    },
    /// The run directory could not be created.
    #[error("creating run directory {dir}")]
    RunDir {
        /// The directory.
        dir: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The run's iceoryx2 resources could not be set up.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// Frames could not be published.
    #[error(transparent)]
    Publish(#[from] PublishError),
    /// The source failed.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// The camera failed.
    #[error(transparent)]
    Render(#[from] sacnav_sim::render::RenderError),
    /// The learner's weights service could not be joined.
    #[error(transparent)]
    Weights(#[from] WeightsSubscribeError),
    /// The collector could not keep pace with the learner.
    #[error(transparent)]
    Pace(#[from] SamplePaceError),
}

/// What a collector published, printed as JSON when it stops.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollectSummary {
    /// The first collector id.
    pub collector: u32,
    /// Environments.
    pub envs: u32,
    /// Steps taken (each publishes one frame per environment).
    pub steps: u64,
    /// Frames delivered.
    pub frames: u64,
    /// Frames written again for a replay that attached after its predecessor died.
    pub resends: u64,
    /// Times a publisher re-attached.
    pub reconnects: u64,
    /// Seconds it ran.
    pub seconds: f64,
    /// Frames delivered per second.
    pub frames_per_s: f64,
    /// The weights version each environment acts with (learned policies only).
    pub policy_versions: Vec<u64>,
    /// Weight blobs refused (learned policies only): failing their checks or not decoding.
    pub weights_refused: u64,
    /// Seconds spent waiting for the learner to sample what was stored
    /// (`learner.sample_ratio`).
    pub paced_s: f64,
    /// Bytes per frame.
    pub frame_bytes: usize,
}

/// What a collector steps: one synthetic stream, or a batch of simulated environments.
enum Stepper {
    Synthetic(SyntheticSource),
    Sim(SimBatch),
}

/// Runs a collector of run directory `dir` until `stop`, a limit, or an error.
pub fn collect(
    dir: &RunDir,
    config: &Config,
    opts: &CollectOptions,
    stop: &AtomicBool,
) -> Result<CollectSummary, CollectError> {
    if !opts.rate.is_finite() || opts.rate < 0.0 {
        return Err(CollectError::Options(format!(
            "--rate must be a non-negative number of frames per second, got {}",
            opts.rate
        )));
    }
    if !opts.seconds.is_finite() || opts.seconds < 0.0 {
        return Err(CollectError::Options(format!(
            "--seconds must be non-negative, got {}",
            opts.seconds
        )));
    }
    if opts.envs > 1 && opts.source == SourceKind::Synthetic {
        return Err(CollectError::Options(format!(
            "--envs {} needs --source sim",
            opts.envs
        )));
    }
    let Some(last_id) = opts.id.checked_add(opts.envs.max(1) - 1) else {
        return Err(CollectError::Options(format!(
            "--id {} with --envs {} overflows the collector ids",
            opts.id, opts.envs
        )));
    };
    dir.create().map_err(|source| CollectError::RunDir {
        dir: dir.root().display().to_string(),
        source,
    })?;
    check_layout_file(dir, config)?;
    let run = RunIpc::for_dir(dir.root())?;
    let mut publishers = (opts.id..=last_id)
        .map(|id| FramePublisher::connect(&run, config, id))
        .collect::<Result<Vec<_>, _>>()?;
    let mut stepper = match opts.source {
        SourceKind::Synthetic => Stepper::Synthetic(SyntheticSource::new(
            &config.layout,
            opts.id,
            opts.first_episode,
            (
                config.collector.episode_len_min,
                config.collector.episode_len_max,
            ),
        )),
        SourceKind::Sim { policy, camera } => {
            let batch = SimBatch::new(
                config,
                opts.id,
                opts.envs,
                opts.first_episode,
                policy,
                camera,
            )?;
            Stepper::Sim(if policy == PolicyKind::Learned {
                batch.with_learned_policy(&run, config)?
            } else {
                batch
            })
        }
    };

    let mut pace = SampleRateLimit::of(config).map(|limit| SamplePace::new(dir, limit));
    let start = Instant::now();
    let period = (opts.rate > 0.0).then(|| Duration::from_secs_f64(1.0 / opts.rate));
    let deadline = (opts.seconds > 0.0).then(|| start + Duration::from_secs_f64(opts.seconds));
    let mut steps = 0u64;
    loop {
        if opts.frames > 0 && steps >= opts.frames {
            break;
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        if let Some(pace) = &mut pace
            && !pace.wait(stop, deadline)?
        {
            break;
        }
        let delivered = match &mut stepper {
            Stepper::Synthetic(source) => {
                FrameSource::advance(source)?;
                publishers[0].publish(stop, |h, body| FrameSource::write(source, h, body))?
            }
            Stepper::Sim(batch) => publish_step(batch, &mut publishers, stop)?,
        };
        if !delivered {
            break;
        }
        steps += 1;
        if let Some(p) = period {
            let due = start + p.mul_f64(steps as f64);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let frames: u64 = publishers.iter().map(|p| p.stats().frames).sum();
    Ok(CollectSummary {
        collector: opts.id,
        envs: opts.envs,
        steps,
        frames,
        resends: publishers.iter().map(|p| p.stats().resends).sum(),
        reconnects: publishers.iter().map(|p| p.stats().reconnects).sum(),
        seconds: secs,
        frames_per_s: frames as f64 / secs.max(1e-9),
        policy_versions: match &stepper {
            Stepper::Sim(batch) => batch.policy_versions(),
            Stepper::Synthetic(_) => Vec::new(),
        },
        weights_refused: match &stepper {
            Stepper::Sim(batch) => batch.weights_refused(),
            Stepper::Synthetic(_) => 0,
        },
        paced_s: pace.as_ref().map_or(0.0, |p| p.waited().as_secs_f64()),
        frame_bytes: config.layout.frame_bytes(),
    })
}

/// Steps every lane of `batch` once and publishes the step's frames: one loaned sample per
/// lane, every view rendered into them at once (the learned policy reads its observations
/// there), then sent. A lane whose frame reached no replay writes it again alone until one
/// takes it. False when stopped first (before the step).
fn publish_step(
    batch: &mut SimBatch,
    publishers: &mut [FramePublisher],
    stop: &AtomicBool,
) -> Result<bool, CollectError> {
    let mut samples: Vec<FrameSample> = Vec::with_capacity(publishers.len());
    for p in publishers.iter_mut() {
        let Some(sample) = p.loan(stop)? else {
            return Ok(false);
        };
        samples.push(sample);
    }
    let mut headers = vec![<FrameHeader as bytemuck::Zeroable>::zeroed(); samples.len()];
    {
        let mut bodies: Vec<&mut [u8]> = samples.iter_mut().map(|s| s.payload_mut()).collect();
        batch.step(&mut headers, &mut bodies)?;
    }
    for (k, (mut sample, header)) in samples.into_iter().zip(headers).enumerate() {
        *sample.user_header_mut() = header;
        if !publishers[k].send(sample)?
            && !publishers[k].publish(stop, |h, body| batch.lane_mut(k).write(h, body))?
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Refuses to start when the replay of this run directory uses another frame layout.
fn check_layout_file(dir: &RunDir, config: &Config) -> Result<(), CollectError> {
    let Ok(text) = std::fs::read_to_string(dir.layout_file()) else {
        return Ok(());
    };
    let theirs = text.trim();
    let ours = config.layout.to_string();
    if theirs != ours {
        return Err(CollectError::LayoutMismatch {
            dir: dir.root().display().to_string(),
            theirs: theirs.to_string(),
            ours,
        });
    }
    Ok(())
}
