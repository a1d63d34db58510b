//! A study file: a base config, arms (a name and the config values it changes), seeds, the
//! budget of each run and the evaluations of each run's policy.
//!
//! ```toml
//! base = "../paper.toml"          # relative to the study file; none: the built-in defaults
//! seeds = [0, 1]
//! [config]                        # values every run sets over the base, before its arm's
//! learner.sample_ratio = 4.0
//! [budget]
//! updates = 8000                  # or env_steps = 2000000: one of the two
//! [eval]
//! split = "test"                  # or "validation"
//! episodes = 120
//! collisions = ["stuck", "slide"]
//! [[arm]]
//! name = "rgb-det"
//! config.learner.modalities = ["rgb", "mask"]
//! [[arm]]
//! name = "rgbd-lidar-det"
//! paper.stuck = { spl = 0.52, sr = 0.66 }   # what the paper reports, for the tables
//! [paper_baselines]
//! tgt = { spl = 0.32, sr = 0.50 }
//! ```

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use sacnav_shared::CollisionMode;

use crate::LearnerBudget;
use serde::Deserialize;

/// Why a study file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StudyFileError {
    /// The file could not be read.
    #[error("cannot read study file {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for a study.
    #[error("study file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the line and the field).
        message: String,
    },
    /// A field is out of range.
    #[error("study file {path}: {field}: {reason}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `budget` or `arm "slide".name`.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// The episodes each run's policy is evaluated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StudySplit {
    /// The fixed test homes.
    Test,
    /// The validation homes.
    Validation,
}

impl StudySplit {
    /// The homes it names.
    pub fn split(self) -> sacnav_sim::home::Split {
        match self {
            Self::Test => sacnav_sim::home::Split::Test,
            Self::Validation => sacnav_sim::home::Split::Validation,
        }
    }

    /// Its name in reports and folders (`test`, `validation`).
    pub fn name(self) -> &'static str {
        self.split().name()
    }
}

/// The evaluations of each run: the same episodes for every arm and seed, once per collision
/// mode.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyEval {
    /// Which homes (default test).
    pub split: StudySplit,
    /// Episodes of each evaluation (default 120).
    pub episodes: u32,
    /// Collision modes each policy is scored with (default stuck).
    pub collisions: Vec<CollisionMode>,
}

impl Default for StudyEval {
    fn default() -> Self {
        Self {
            split: StudySplit::Test,
            episodes: 120,
            collisions: vec![CollisionMode::Stuck],
        }
    }
}

/// A score the paper reports, to set beside the study's.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PaperScore {
    /// SPL.
    pub spl: f64,
    /// Success rate, where the paper gives it.
    #[serde(default)]
    pub sr: Option<f64>,
}

/// What the paper reports for an arm: its score by collision mode (`stuck`, `slide`) and its
/// SPL by goal class.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperArm {
    /// With stuck collisions.
    #[serde(default)]
    pub stuck: Option<PaperScore>,
    /// With sliding collisions.
    #[serde(default)]
    pub slide: Option<PaperScore>,
    /// SPL by goal class (stuck collisions).
    #[serde(default)]
    pub by_class: std::collections::BTreeMap<String, f64>,
}

impl PaperArm {
    /// The score with collisions `mode`, if the paper gives one.
    pub fn score(&self, mode: CollisionMode) -> Option<PaperScore> {
        match mode {
            CollisionMode::Stuck => self.stuck,
            CollisionMode::Slide => self.slide,
        }
    }
}

/// One arm of a study: a name and the config values it sets over the base.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyArm {
    /// The arm's name: lower-case letters, digits, `-` and `_` (it names the runs' folders).
    pub name: String,
    /// Config tables and fields set over the base config (none: the base as it is).
    #[serde(default)]
    pub config: toml::Table,
    /// What the paper reports for it (for the tables; nothing is run from it).
    #[serde(default)]
    pub paper: PaperArm,
}

/// Whether config values `table` set `learner.seed`.
fn sets_seed(table: &toml::Table) -> bool {
    table
        .get("learner")
        .and_then(toml::Value::as_table)
        .is_some_and(|l| l.contains_key("seed"))
}

/// A study as written, checked ([`StudyFile::load`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The base config, relative to the study file (none: the built-in defaults).
    #[serde(default)]
    pub base: Option<PathBuf>,
    /// Config values every run (and the baselines) sets over the base, before its arm's own
    /// (none: the base as it is).
    #[serde(default)]
    pub config: toml::Table,
    /// The seeds every arm is trained with (`learner.seed` of each run).
    pub seeds: Vec<u64>,
    /// What each run may spend (one of updates and environment steps).
    pub budget: LearnerBudget,
    /// How each run's policy is evaluated.
    #[serde(default)]
    pub eval: StudyEval,
    /// The arms, in the order they run.
    #[serde(rename = "arm")]
    pub arms: Vec<StudyArm>,
    /// What the paper reports for the baselines (`tgt`, `roomba`, ...), stuck collisions.
    #[serde(default)]
    pub paper_baselines: std::collections::BTreeMap<String, PaperScore>,
}

/// Most episodes one evaluation may have.
const MAX_EPISODES: u32 = 100_000;

impl StudyFile {
    /// Reads and checks the study file at `path`.
    pub fn load(path: &Path) -> Result<Self, StudyFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses and checks study TOML; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, StudyFileError> {
        let file: Self = toml::from_str(text).map_err(|e| StudyFileError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        file.check(path)?;
        Ok(file)
    }

    fn check(&self, path: &Path) -> Result<(), StudyFileError> {
        let bad = |field: String, reason: &str| StudyFileError::Field {
            path: path.to_path_buf(),
            field,
            reason: reason.to_string(),
        };
        if self.seeds.is_empty() {
            return Err(bad("seeds".into(), "name at least one seed"));
        }
        if self.seeds.iter().collect::<BTreeSet<_>>().len() != self.seeds.len() {
            return Err(bad("seeds".into(), "each seed at most once"));
        }
        match (self.budget.updates, self.budget.env_steps) {
            (Some(0), _) | (_, Some(0)) => {
                return Err(bad("budget".into(), "must be positive"));
            }
            (Some(_), None) | (None, Some(_)) => {}
            _ => {
                return Err(bad(
                    "budget".into(),
                    "set one of updates and env_steps, not both or neither",
                ));
            }
        }
        if !(1..=MAX_EPISODES).contains(&self.eval.episodes) {
            return Err(bad(
                "eval.episodes".into(),
                &format!("must be within 1..={MAX_EPISODES}"),
            ));
        }
        if self.eval.collisions.is_empty() {
            return Err(bad("eval.collisions".into(), "name at least one mode"));
        }
        if self.arms.is_empty() {
            return Err(bad("arm".into(), "name at least one arm"));
        }
        let mut names = BTreeSet::new();
        for arm in &self.arms {
            let field = format!("arm {:?}.name", arm.name);
            let fits =
                |c: char| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_';
            if arm.name.is_empty() || arm.name.len() > 64 || !arm.name.chars().all(fits) {
                return Err(bad(
                    field,
                    "must be 1 to 64 of a-z, 0-9, '-' and '_' (it names the runs' folders)",
                ));
            }
            if !names.insert(arm.name.as_str()) {
                return Err(bad(field, "two arms have this name"));
            }
            if sets_seed(&arm.config) {
                return Err(bad(
                    format!("arm {:?}.config.learner.seed", arm.name),
                    "the study's seeds set each run's learner.seed",
                ));
            }
        }
        if sets_seed(&self.config) {
            return Err(bad(
                "config.learner.seed".into(),
                "the study's seeds set each run's learner.seed",
            ));
        }
        Ok(())
    }

    /// The base config file, resolved against the study file's folder.
    pub fn base_path(&self, study: &Path) -> Option<PathBuf> {
        let base = self.base.as_ref()?;
        Some(match study.parent() {
            Some(dir) if base.is_relative() => dir.join(base),
            _ => base.clone(),
        })
    }
}
