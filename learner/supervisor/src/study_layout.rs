//! Every path of a study: the runs' big files in one folder, the small results in another.

use std::path::{Path, PathBuf};

use sacnav_shared::{CollisionMode, RunDir};

/// The folders of a study and every file in them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudyLayout {
    runs: PathBuf,
    results: PathBuf,
}

impl StudyLayout {
    /// A study with its runs under `runs` and its results under `results`.
    pub fn new(runs: impl Into<PathBuf>, results: impl Into<PathBuf>) -> Self {
        Self {
            runs: runs.into(),
            results: results.into(),
        }
    }

    /// The folder of the runs' big files.
    pub fn runs(&self) -> &Path {
        &self.runs
    }

    /// The folder of the small results.
    pub fn results(&self) -> &Path {
        &self.results
    }

    /// The run directory of run `name` (replay, learner, logs).
    pub fn run_dir(&self, name: &str) -> RunDir {
        RunDir::new(self.runs.join(name))
    }

    /// The config the study gives run `name`'s processes, inside its run directory (apart
    /// from the `config.toml` the replay writes there).
    pub fn run_config(&self, name: &str) -> PathBuf {
        self.runs.join(name).join("study-config.toml")
    }

    /// The record of run `name`'s finished training, inside its run directory.
    pub fn trained_json(&self, name: &str) -> PathBuf {
        self.runs.join(name).join("trained.json")
    }

    /// The progress samples of run `name` while it trains, inside its run directory.
    pub fn training_progress(&self, name: &str) -> PathBuf {
        self.runs.join(name).join("study-progress.jsonl")
    }

    /// The small results of run `name`.
    pub fn result_dir(&self, name: &str) -> PathBuf {
        self.results.join("runs").join(name)
    }

    /// Run `name`'s whole config, as kept with its results.
    pub fn result_config(&self, name: &str) -> PathBuf {
        self.result_dir(name).join("config.toml")
    }

    /// Run `name`'s evaluation with collisions `mode`.
    pub fn eval_json(&self, name: &str, mode: CollisionMode) -> PathBuf {
        self.result_dir(name)
            .join(format!("eval-{}.json", mode.name()))
    }

    /// Run `name`'s learning curve (its progress samples).
    pub fn result_progress(&self, name: &str) -> PathBuf {
        self.result_dir(name).join("progress.jsonl")
    }

    /// Run `name`'s result: written last, it marks the run finished.
    pub fn result_json(&self, name: &str) -> PathBuf {
        self.result_dir(name).join("result.json")
    }

    /// The folder of the baselines' evaluations.
    pub fn baselines(&self) -> PathBuf {
        self.results.join("baselines")
    }

    /// Baseline `policy`'s evaluation with collisions `mode`.
    pub fn baseline_json(&self, policy: &str, mode: CollisionMode) -> PathBuf {
        self.baselines()
            .join(format!("{policy}-{}.json", mode.name()))
    }

    /// The study's log: one JSON line per training started and per run finished.
    pub fn log(&self) -> PathBuf {
        self.results.join("log.jsonl")
    }

    /// The reports of what people drove in the viewer on `split` with `mode` collisions,
    /// one a rater, kept from the runs' directories (`<rater>.json`).
    pub fn human(&self, split: &str, mode: CollisionMode) -> PathBuf {
        self.results
            .join("human")
            .join(format!("{split}-{}", mode.name()))
    }

    /// The tables as Markdown.
    pub fn table_md(&self) -> PathBuf {
        self.results.join("table.md")
    }

    /// The tables as JSON.
    pub fn table_json(&self) -> PathBuf {
        self.results.join("table.json")
    }

    /// SPL by start distance, per arm.
    pub fn by_distance_png(&self) -> PathBuf {
        self.results.join("spl-by-distance.png")
    }

    /// The learning curves, per arm.
    pub fn curves_png(&self) -> PathBuf {
        self.results.join("learning-curves.png")
    }
}
