//! Where a collector's frames come from.

use sacnav_shared::{FrameHeader, SyntheticSource};
use sacnav_sim::episode_seed;

use sacnav_policy::{FramePolicyError, NavPolicyError};
use sacnav_sim::render::RenderError;
use sacnav_sim::{Env, EpisodeMode, Policy, RandomPolicy, ResetError, RoombaPolicy};

/// Why a source cannot produce its next frame.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// No episode could start.
    #[error(transparent)]
    Reset(#[from] ResetError),
    /// The camera failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The learned policy could not start.
    #[error(transparent)]
    Policy(#[from] FramePolicyError),
    /// The learned policy could not read the observation.
    #[error(transparent)]
    Act(#[from] NavPolicyError),
}

/// A stream of frames: `advance` moves to the next step, `write` writes its frame (and writes
/// the same bytes again when called again, for a re-send).
pub trait FrameSource {
    /// Moves to the next step (reporting a failure of the previous `write` too).
    fn advance(&mut self) -> Result<(), SourceError>;
    /// Writes the current step's frame in place.
    fn write(&mut self, header: &mut FrameHeader, body: &mut [u8]);
}

impl FrameSource for SyntheticSource {
    fn advance(&mut self) -> Result<(), SourceError> {
        SyntheticSource::advance(self);
        Ok(())
    }

    fn write(&mut self, header: &mut FrameHeader, body: &mut [u8]) {
        SyntheticSource::write(self, header, body);
    }
}

/// Which policy drives a simulated collector (also the collector's `--policy` values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolicyKind {
    /// Uniformly random twists within the limits.
    Random,
    /// Straight until a collision, then turn a random way until free.
    Roomba,
    /// The learner's newest published actor, swapped in between steps as new weights arrive
    /// (random twists until the first arrive).
    Learned,
}

/// Frames from the simulator: episodes in generated training homes, driven by a scripted
/// policy; episode `e` of collector `c` is seeded from (c, e).
pub struct SimSource {
    env: Env,
    policy: Box<dyn Policy + Send>,
    collector_id: u32,
    episode_id: u64,
    started: bool,
    failed: Option<RenderError>,
}

impl std::fmt::Debug for SimSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimSource")
            .field("collector_id", &self.collector_id)
            .field("episode_id", &self.episode_id)
            .finish()
    }
}

impl SimSource {
    /// A source for collector `collector_id`, starting at episode `first_episode`.
    pub fn new(
        config: &sacnav_shared::Config,
        collector_id: u32,
        first_episode: u64,
        policy: PolicyKind,
    ) -> Self {
        let seed = episode_seed(collector_id, first_episode);
        let policy: Box<dyn Policy + Send> = match policy {
            PolicyKind::Random | PolicyKind::Learned => {
                Box::new(RandomPolicy::new(seed, &config.sim))
            }
            PolicyKind::Roomba => Box::new(RoombaPolicy::new(seed, &config.sim)),
        };
        Self {
            env: Env::new(config, EpisodeMode::Collect),
            policy,
            collector_id,
            episode_id: first_episode,
            started: false,
            failed: None,
        }
    }

    /// Turns the camera on (see [`Env::enable_camera`]).
    pub fn with_camera(mut self) -> Result<Self, RenderError> {
        self.env.enable_camera()?;
        Ok(self)
    }

    /// Turns the camera on with a renderer shared by a batch (see [`Env::share_camera`]).
    pub fn with_shared_camera(
        mut self,
        renderer: std::sync::Arc<std::sync::Mutex<sacnav_sim::render::Renderer>>,
        slot: usize,
    ) -> Self {
        self.env.share_camera(renderer, slot);
        self
    }

    /// Starts the next episode if none runs (reporting a failure of the previous
    /// [`FrameSource::write`] first); true when one started.
    pub fn begin_episode_if_ended(&mut self) -> Result<bool, SourceError> {
        if let Some(e) = self.failed.take() {
            return Err(e.into());
        }
        if self.env.running() {
            return Ok(false);
        }
        if self.started {
            self.episode_id += 1;
        }
        self.started = true;
        self.env
            .reset(episode_seed(self.collector_id, self.episode_id))?;
        Ok(true)
    }

    /// Takes one step with the scripted policy's action.
    pub fn step_scripted(&mut self) {
        if let Some(obs) = self.env.observation() {
            let action = self.policy.act(obs);
            self.env.step(action);
        }
    }

    /// Takes one step with `action` (linear m/s, angular rad/s).
    pub fn step_with(&mut self, action: [f32; 2]) {
        self.env.step(action);
    }

    /// The environment.
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// The environment, to render its view as part of a batch.
    pub fn env_mut(&mut self) -> &mut Env {
        &mut self.env
    }

    /// The collector id its frames carry (and its service is named by).
    pub fn collector_id(&self) -> u32 {
        self.collector_id
    }

    /// The episode running now.
    pub fn episode_id(&self) -> u64 {
        self.episode_id
    }
}

impl FrameSource for SimSource {
    fn advance(&mut self) -> Result<(), SourceError> {
        self.begin_episode_if_ended()?;
        self.step_scripted();
        Ok(())
    }

    fn write(&mut self, header: &mut FrameHeader, body: &mut [u8]) {
        if let Err(e) = self
            .env
            .write_frame(self.collector_id, self.episode_id, header, body)
        {
            // The frame goes out without images; the next `advance` reports the failure.
            self.failed = Some(e);
        }
    }
}
