//! Held-out evaluations of a training run's newest checkpoint, while it trains.

use std::path::{Path, PathBuf};

use sacnav_policy::{NavNetSpec, NavPolicyError, policy_bytes_from_checkpoint, resolve_checkpoint};
use sacnav_shared::{
    CheckpointDir, CheckpointError, Config, RunDir, copy_checkpoint, latest_checkpoint,
};
use sacnav_sim::home::Split;
use serde::{Deserialize, Serialize};

use crate::json_lines::{JsonLinesError, read_json_lines};
use crate::metrics::EvalReport;
use crate::runner::{EvalError, run_eval_learned};
use crate::train_progress::{ProgressError, ProgressSample};
use sacnav_sim::episode_set;

/// The learned policy of one checkpoint on the held-out episode set: a line of
/// `report/heldout.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldOutPoint {
    /// Success rate (as in `report`; first, so a script finds it without parsing JSON).
    pub sr: f64,
    /// Mean SPL.
    pub spl: f64,
    /// The checkpoint's update count.
    pub updates: u64,
    /// Frames the replay had stored when the evaluation started.
    pub frames: u64,
    /// When the evaluation started, seconds since the Unix epoch.
    pub unix_s: f64,
    /// The checkpoint evaluated.
    pub checkpoint: PathBuf,
    /// Whether it scored best so far and was kept as `report/best/ckpt-<updates>`.
    #[serde(default)]
    pub best: bool,
    /// The full report.
    pub report: EvalReport,
}

/// Why a checkpoint could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum HeldOutError {
    /// The run has no complete checkpoint yet.
    #[error("no complete checkpoint in {0} yet")]
    NoCheckpoint(PathBuf),
    /// The checkpoint's name does not carry its update count.
    #[error("{0} is not named ckpt-<updates>")]
    Unnamed(PathBuf),
    /// The checkpoint's actor could not be loaded.
    #[error("loading {path} (evaluate with the config the learner trained with): {source}")]
    Policy {
        /// The checkpoint.
        path: PathBuf,
        /// Why.
        #[source]
        source: NavPolicyError,
    },
    /// The episode set is empty.
    #[error("the held-out episode set is empty (episodes per floor {0})")]
    NoEpisodes(usize),
    /// The evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The run's progress could not be read.
    #[error(transparent)]
    Progress(#[from] ProgressError),
    /// The earlier held-out evaluations could not be read.
    #[error(transparent)]
    Lines(#[from] JsonLinesError),
    /// The checkpoint could not be copied.
    #[error(transparent)]
    Copy(#[from] CheckpointError),
}

impl HeldOutPoint {
    /// This evaluation as TensorBoard scalars (`heldout/sr`, `heldout/spl`), logged at the
    /// checkpoint's update count.
    pub fn scalars(&self) -> [(&'static str, f64); 2] {
        [("heldout/sr", self.sr), ("heldout/spl", self.spl)]
    }

    /// Evaluates the newest complete checkpoint of `run` with the learned policy on
    /// `episodes_per_floor` episodes of every floor of `split`, on `threads` threads. The
    /// same checkpoint and set give the same report.
    pub fn evaluate(
        run: &RunDir,
        config: &Config,
        split: Split,
        episodes_per_floor: usize,
        threads: usize,
    ) -> Result<Self, HeldOutError> {
        let progress = ProgressSample::take(run)?;
        let newest = newest_checkpoint(run)?;
        let updates = CheckpointDir::new(&newest)
            .updates()
            .ok_or_else(|| HeldOutError::Unnamed(newest.clone()))?;
        // Evaluated from a copy, which stays if it scores best: the learner deletes old
        // checkpoints as it goes.
        let ckpt = copy_checkpoint(&newest, &run.candidate_checkpoints(), 1)?;
        let record = load_policy(config, &ckpt)?;
        let specs = episode_set(split, episodes_per_floor, &config.home);
        if specs.is_empty() {
            return Err(HeldOutError::NoEpisodes(episodes_per_floor));
        }
        let results = run_eval_learned(config, &record, &specs, threads)?;
        let report = EvalReport::new(
            "learned",
            split.name(),
            config.sim.collision.name(),
            &results,
        );
        Ok(Self {
            sr: report.sr,
            spl: report.spl,
            updates,
            frames: progress.frames,
            unix_s: progress.unix_s,
            checkpoint: newest,
            best: false,
            report,
        })
    }

    /// Whether this point beats every one of `earlier`: a higher success rate, or the same
    /// and a higher SPL.
    pub fn beats(&self, earlier: &[HeldOutPoint]) -> bool {
        earlier.iter().all(|e| (self.sr, self.spl) > (e.sr, e.spl))
    }

    /// Marks this point as the run's best and keeps its checkpoint (the copy
    /// [`HeldOutPoint::evaluate`] made) as `report/best/ckpt-<updates>` when it
    /// [beats](HeldOutPoint::beats) every earlier point of the run's `heldout.jsonl`.
    /// Returns whether it did.
    pub fn keep_if_best(&mut self, run: &RunDir) -> Result<bool, HeldOutError> {
        let earlier: Vec<HeldOutPoint> = read_json_lines(&run.heldout_file())?;
        let have_best = latest_checkpoint(&run.best_checkpoints())?.is_some();
        if have_best && !self.beats(&earlier) {
            return Ok(false);
        }
        let candidate = run
            .candidate_checkpoints()
            .join(CheckpointDir::name(self.updates));
        copy_checkpoint(&candidate, &run.best_checkpoints(), 1)?;
        self.best = true;
        Ok(true)
    }
}

/// The newest complete checkpoint of the run in `run`.
pub(crate) fn newest_checkpoint(run: &RunDir) -> Result<PathBuf, HeldOutError> {
    resolve_checkpoint(run.root()).ok_or_else(|| HeldOutError::NoCheckpoint(run.checkpoints()))
}

/// The actor's weights of checkpoint `ckpt`, for a network of `config`.
pub(crate) fn load_policy(config: &Config, ckpt: &Path) -> Result<Vec<u8>, HeldOutError> {
    policy_bytes_from_checkpoint(&NavNetSpec::from_config(config), ckpt).map_err(|source| {
        HeldOutError::Policy {
            path: ckpt.to_path_buf(),
            source,
        }
    })
}
