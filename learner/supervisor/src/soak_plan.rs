//! A soak's command line checked and resolved.

use std::path::PathBuf;
use std::time::Duration;

use sacnav_shared::RunDir;

use crate::{LaunchArgs, LaunchPlan, LaunchPlanError, SoakArgs};

/// The processes whose memory the soak judges: the long-lived ones of the run.
pub const WATCHED: [&str; 3] = ["replay", "learner", "collector-0"];

/// A soak command line that cannot start.
#[derive(Debug, thiserror::Error)]
pub enum SoakPlanError {
    /// The directory holds something.
    #[error(
        "{0} is not empty; remove it (sacnav-replay clean --dir DIR, then rm -r DIR) or pick another --dir"
    )]
    DirNotEmpty(PathBuf),
    /// The launch it makes is refused.
    #[error(transparent)]
    Launch(#[from] LaunchPlanError),
}

/// A soak, checked.
#[derive(Debug, Clone)]
pub struct SoakPlan {
    /// The launch it runs (the learner, learned sim collectors, until stopped), with the
    /// status lines going to `logs/launcher.out`.
    pub launch: LaunchPlan,
    /// Its length.
    pub total: Duration,
    /// Seconds between collector kills.
    pub collector_every: u64,
    /// Seconds between replay kills.
    pub replay_every: u64,
    /// Seconds between learner kills.
    pub learner_every: u64,
    /// Seed of the choice of collector victims.
    pub seed: u64,
}

impl SoakPlan {
    /// Checks `args`: the launch they make, and a run directory that is new or empty.
    ///
    /// # Errors
    /// [`SoakPlanError`] naming what is wrong.
    pub fn new(args: &SoakArgs) -> Result<Self, SoakPlanError> {
        let seconds = args
            .seconds
            .or(args.minutes.map(|m| m.saturating_mul(60)))
            .unwrap_or(60);
        let mut launch = LaunchPlan::new(&LaunchArgs::learning(
            args.dir.clone(),
            args.config.clone(),
            args.collectors,
            args.envs,
            0,
            args.bin_dir.clone(),
        ))?;
        let root = launch.run.root();
        if std::fs::read_dir(root).is_ok_and(|mut entries| entries.next().is_some()) {
            return Err(SoakPlanError::DirNotEmpty(args.dir.clone()));
        }
        launch.status_out = Some(launch.run.process_out("launcher"));
        let seed = args.seed.unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        });
        Ok(Self {
            launch,
            total: Duration::from_secs(seconds),
            collector_every: args.collector_every,
            replay_every: args.replay_every,
            learner_every: args.learner_every,
            seed,
        })
    }

    /// The run directory.
    pub fn run(&self) -> &RunDir {
        &self.launch.run
    }

    /// The soak time of the first memory figures: minute 5, or a quarter of a shorter soak.
    pub fn memory_from_s(&self) -> u64 {
        (self.total.as_secs() / 4).min(300)
    }
}
