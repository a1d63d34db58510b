//! The runs of a study: every arm with every seed, each with its whole, checked config.

use std::path::{Path, PathBuf};

use sacnav_shared::{Config, ConfigError};

use crate::LearnerBudget;
use crate::study_file::{PaperArm, PaperScore, StudyEval, StudyFile};

/// Why a study's runs could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum StudyPlanError {
    /// The base config could not be read or is not TOML.
    #[error("the study's base config {path}: {reason}")]
    Base {
        /// The base config file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An arm changes what the baselines' episodes are made of.
    #[error(
        "arm {arm:?} changes {field}: every arm is scored on the base config's episodes, beside the baselines"
    )]
    Episodes {
        /// The arm.
        arm: String,
        /// The table or field it changes.
        field: &'static str,
    },
    /// An arm's config, over the base and with a seed, is not a valid config.
    #[error("arm {arm:?}, seed {seed}")]
    Config {
        /// The arm.
        arm: String,
        /// The seed.
        seed: u64,
        /// What the config check said (it names the field).
        #[source]
        source: ConfigError,
    },
}

/// One run of a study: an arm trained with one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// The arm.
    pub arm: String,
    /// The seed (`learner.seed`).
    pub seed: u64,
    /// The run's folder name, `<arm>-seed<seed>`.
    pub name: String,
    /// The run's whole config: the base, the arm's values over it, the seed.
    pub config: Config,
}

/// Every run of a study, arm by arm, each arm's seeds in the study's order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    /// The runs, in the order they run.
    pub runs: Vec<PlannedRun>,
    /// What each run may spend.
    pub budget: LearnerBudget,
    /// How each run's policy is evaluated.
    pub eval: StudyEval,
    /// The base config with the study's `[config]`: the baselines are scored with it.
    pub base: Config,
    /// The arms in order, each with what the paper reports for it.
    pub arms: Vec<(String, PaperArm)>,
    /// What the paper reports for the baselines.
    pub paper_baselines: std::collections::BTreeMap<String, PaperScore>,
}

impl StudyPlan {
    /// The runs of `file` (read from `study`, against which its base is resolved); every
    /// run's config is checked, so a study that plans runs to its end.
    pub fn new(file: &StudyFile, study: &Path) -> Result<Self, StudyPlanError> {
        let base = match file.base_path(study) {
            Some(path) => {
                let text = std::fs::read_to_string(&path).map_err(|e| StudyPlanError::Base {
                    path: path.clone(),
                    reason: e.to_string(),
                })?;
                text.parse::<toml::Table>()
                    .map_err(|e| StudyPlanError::Base {
                        path: path.clone(),
                        reason: e.to_string(),
                    })?
            }
            None => toml::Table::new(),
        };
        let mut base = base;
        merge(&mut base, &file.config);
        let base_config =
            Config::from_toml(&base.to_string(), "the study's base").map_err(|source| {
                StudyPlanError::Config {
                    arm: "(base)".into(),
                    seed: 0,
                    source,
                }
            })?;
        let mut runs = Vec::with_capacity(file.arms.len() * file.seeds.len());
        for arm in &file.arms {
            for &seed in &file.seeds {
                let mut table = base.clone();
                merge(&mut table, &arm.config);
                let learner = table
                    .entry("learner")
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let Some(learner) = learner.as_table_mut() {
                    // TOML integers are i64; a seed past it keeps its bits.
                    learner.insert("seed".into(), toml::Value::Integer(seed as i64));
                }
                let origin = format!("arm {:?}, seed {seed}", arm.name);
                let config = Config::from_toml(&table.to_string(), &origin).map_err(|source| {
                    StudyPlanError::Config {
                        arm: arm.name.clone(),
                        seed,
                        source,
                    }
                })?;
                if let Some(field) = episodes_changed(&base_config, &config) {
                    return Err(StudyPlanError::Episodes {
                        arm: arm.name.clone(),
                        field,
                    });
                }
                runs.push(PlannedRun {
                    arm: arm.name.clone(),
                    seed,
                    name: format!("{}-seed{seed}", arm.name),
                    config,
                });
            }
        }
        Ok(Self {
            runs,
            budget: file.budget,
            eval: file.eval.clone(),
            base: base_config,
            arms: file
                .arms
                .iter()
                .map(|a| (a.name.clone(), a.paper.clone()))
                .collect(),
            paper_baselines: file.paper_baselines.clone(),
        })
    }
}

impl StudyPlan {
    /// Each pair of arms alike but for the goal mask (Det), as `(with, without)`: arm
    /// `without` reads no mask, and arm `with` reads the same sensors and the mask, with
    /// every other config value the same (their first seeds' runs compared), in the study's
    /// order.
    pub fn det_pairs(&self) -> Vec<(String, String)> {
        let first = |arm: &str| self.runs.iter().find(|r| r.arm == arm);
        let mut pairs = Vec::new();
        for (without, _) in &self.arms {
            let Some(plain) = first(without) else {
                continue;
            };
            if plain.config.learner.mask() {
                continue;
            }
            for (with, _) in &self.arms {
                let Some(det) = first(with) else {
                    continue;
                };
                if !det.config.learner.mask() || det.seed != plain.seed {
                    continue;
                }
                let mut masked = det.config.clone();
                masked
                    .learner
                    .modalities
                    .retain(|m| m != "mask" && m != "det");
                let mut sensors = plain.config.clone();
                sensors
                    .learner
                    .modalities
                    .retain(|m| m != "mask" && m != "det");
                let sorted = |c: &mut Config| c.learner.modalities.sort_unstable();
                sorted(&mut masked);
                sorted(&mut sensors);
                if masked == sensors {
                    pairs.push((with.clone(), without.clone()));
                }
            }
        }
        pairs
    }
}

/// What of `run` differs from `base` that would change the evaluation episodes or how a
/// scripted policy drives them (the homes, the episodes' length and starts, the robot's
/// motion); `None` when nothing does. Rewards, collisions and sensors may differ.
fn episodes_changed(base: &Config, run: &Config) -> Option<&'static str> {
    let (b, r) = (&base.sim, &run.sim);
    let fields: [(&'static str, bool); 7] = [
        ("[home]", base.home != run.home),
        ("sim.eval_steps", b.eval_steps != r.eval_steps),
        (
            "sim.min_start_distance",
            b.min_start_distance != r.min_start_distance,
        ),
        (
            "sim.max_start_distance",
            b.max_start_distance != r.max_start_distance,
        ),
        (
            "sim.control_period_s",
            b.control_period_s != r.control_period_s,
        ),
        ("sim.max_linear", b.max_linear != r.max_linear),
        ("sim.max_angular", b.max_angular != r.max_angular),
    ];
    fields
        .into_iter()
        .find(|&(_, changed)| changed)
        .map(|(f, _)| f)
}

impl StudyPlan {
    /// One line per run (its folder name, arm and seed), then the budget and the
    /// evaluations.
    pub fn lines(&self) -> Vec<String> {
        let mut lines: Vec<String> = self
            .runs
            .iter()
            .map(|r| format!("{:<32} arm {:<24} seed {}", r.name, r.arm, r.seed))
            .collect();
        lines.push(match (self.budget.updates, self.budget.env_steps) {
            (Some(u), _) => format!("{} runs, {u} updates each", self.runs.len()),
            (None, Some(s)) => format!("{} runs, {s} environment steps each", self.runs.len()),
            (None, None) => format!("{} runs", self.runs.len()),
        });
        let modes: Vec<&str> = self.eval.collisions.iter().map(|c| c.name()).collect();
        lines.push(format!(
            "each evaluated on {} {} episodes, collisions {}",
            self.eval.episodes,
            match self.eval.split {
                crate::study_file::StudySplit::Test => "test",
                crate::study_file::StudySplit::Validation => "validation",
            },
            modes.join(" and ")
        ));
        lines
    }

    /// Writes each run's whole config to `dir/<name>.toml` (every field, as
    /// `scripts/train.sh --config` takes it); the paths written.
    pub fn write_configs(&self, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir)?;
        self.runs
            .iter()
            .map(|r| {
                let path = dir.join(format!("{}.toml", r.name));
                sacnav_shared::write_atomic(&path, r.config.to_toml().as_bytes())?;
                Ok(path)
            })
            .collect()
    }
}

/// Sets every value of `over` in `into`: tables merge key by key, anything else replaces.
fn merge(into: &mut toml::Table, over: &toml::Table) {
    for (key, value) in over {
        match (into.get_mut(key), value) {
            (Some(toml::Value::Table(mine)), toml::Value::Table(theirs)) => merge(mine, theirs),
            _ => {
                into.insert(key.clone(), value.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study_file::StudySplit;
    use sacnav_shared::CollisionMode;

    const TINY: &str = r#"
base = "base.toml"
seeds = [3, 1]
[config]
learner.lr = 0.002
learner.modalities = ["rgb"]
[budget]
updates = 40
[eval]
split = "validation"
episodes = 12
collisions = ["stuck", "slide"]
[[arm]]
name = "rgb-det"
config.learner.modalities = ["rgb", "mask"]
[[arm]]
name = "slide"
[arm.config.sim]
collision = "slide"
"#;

    fn study(dir: &Path, text: &str) -> Result<StudyPlan, String> {
        let path = dir.join("tiny.toml");
        let file = StudyFile::from_toml(text, &path).map_err(|e| e.to_string())?;
        StudyPlan::new(&file, &path).map_err(|e| {
            let cause = std::error::Error::source(&e).map(ToString::to_string);
            format!("{e}: {}", cause.unwrap_or_default())
        })
    }

    #[test]
    fn every_arm_runs_with_every_seed_over_the_base() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("base.toml"),
            "[learner]\nlr = 0.001\nmodalities = [\"depth\"]\n[sim]\nprogress_weight = 1.0\n",
        )
        .unwrap();
        let plan = study(dir.path(), TINY).unwrap();
        let names: Vec<&str> = plan.runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "rgb-det-seed3",
                "rgb-det-seed1",
                "slide-seed3",
                "slide-seed1"
            ]
        );
        let [rgb, _, slide, _] = &plan.runs[..] else {
            panic!("{names:?}");
        };
        // The arm's values over the base's, the base's where the arm says nothing.
        assert!(rgb.config.learner.rgb() && rgb.config.learner.mask());
        assert!(!rgb.config.learner.depth() && !rgb.config.learner.lidar());
        assert_eq!(rgb.config.sim.collision, CollisionMode::Stuck);
        // The study's [config] over the base's, the arm's over both.
        assert!(slide.config.learner.rgb() && !slide.config.learner.depth());
        assert_eq!(slide.config.sim.collision, CollisionMode::Slide);
        assert_eq!(plan.base.learner.lr, 0.002);
        for run in &plan.runs {
            assert_eq!(run.config.learner.lr, 0.002);
            assert_eq!(run.config.sim.progress_weight, 1.0);
            assert_eq!(run.config.learner.seed, run.seed);
        }
        assert_eq!(plan.budget.updates, Some(40));
        let lines = plan.lines();
        assert_eq!(lines[4], "4 runs, 40 updates each");
        assert_eq!(
            lines[5],
            "each evaluated on 12 validation episodes, collisions stuck and slide"
        );
        // Each run's config file, read back, is the run's config.
        let written = plan.write_configs(&dir.path().join("configs")).unwrap();
        assert_eq!(written.len(), 4);
        for (path, run) in written.iter().zip(&plan.runs) {
            assert_eq!(Config::load(Some(path)).unwrap(), run.config);
        }
        assert_eq!(plan.eval.split, StudySplit::Validation);
        assert_eq!(
            plan.eval.collisions,
            [CollisionMode::Stuck, CollisionMode::Slide]
        );
    }

    #[test]
    fn arms_alike_but_for_the_goal_mask_are_paired() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("base.toml"), "").unwrap();
        // "slide" reads RGB alone but also slides: no pair.
        assert_eq!(study(dir.path(), TINY).unwrap().det_pairs(), []);
        let text = format!(
            "{TINY}[[arm]]\nname = \"rgb\"\n[[arm]]\nname = \"rgb-det-again\"\nconfig.learner.modalities = [\"det\", \"rgb\"]\n"
        );
        let pairs = study(dir.path(), &text).unwrap().det_pairs();
        let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
        assert_eq!(
            pairs,
            [pair("rgb-det", "rgb"), pair("rgb-det-again", "rgb")]
        );
    }

    #[test]
    fn the_shipped_table_1_study_plans_its_fourteen_runs() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/studies/table1.toml");
        let file = StudyFile::load(&path).unwrap();
        let plan = StudyPlan::new(&file, &path).unwrap();
        assert_eq!(plan.runs.len(), 14);
        let slide = plan
            .runs
            .iter()
            .filter(|r| r.config.sim.collision == CollisionMode::Slide);
        assert_eq!(slide.count(), 2);
        let no_det = plan
            .runs
            .iter()
            .filter(|r| !r.config.learner.mask())
            .count();
        assert_eq!(no_det, 2);
        assert_eq!(
            plan.det_pairs(),
            [("rgbd-lidar-det".to_string(), "rgbd-lidar".to_string())]
        );
        // Every run keeps the paper's task: its replay size and α.
        let paper = Config::load(Some(&path.with_file_name("../paper.toml"))).unwrap();
        for run in &plan.runs {
            assert_eq!(run.config.replay, paper.replay, "{}", run.name);
            assert_eq!(
                run.config.learner.initial_alpha,
                paper.learner.initial_alpha
            );
            assert_eq!(run.config.learner.sample_ratio, 4.0, "{}", run.name);
        }
    }

    #[test]
    fn a_bad_study_is_refused_naming_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let defaults = TINY.replace("base = \"base.toml\"\n", "");
        assert_eq!(study(dir.path(), &defaults).unwrap().runs.len(), 4);
        let e = study(dir.path(), TINY).unwrap_err();
        assert!(e.contains("base.toml"), "{e}");
        for (from, to, says) in [
            (
                "seeds = [3, 1]",
                "seeds = []",
                "seeds: name at least one seed",
            ),
            (
                "seeds = [3, 1]",
                "seeds = [3, 3]",
                "seeds: each seed at most once",
            ),
            (
                "updates = 40",
                "updates = 40\nenv_steps = 9",
                "budget: set one of",
            ),
            ("updates = 40", "updates = 0", "budget: must be positive"),
            (
                "episodes = 12",
                "episodes = 0",
                "eval.episodes: must be within",
            ),
            (
                "name = \"slide\"",
                "name = \"rgb-det\"",
                "two arms have this name",
            ),
            (
                "name = \"slide\"",
                "name = \"Slide Arm\"",
                "arm \"Slide Arm\".name",
            ),
            (
                "collision = \"slide\"",
                "collision = \"slide\"\n[arm.config.learner]\nseed = 4",
                "arm \"slide\".config.learner.seed",
            ),
            (
                "learner.lr = 0.002",
                "learner.seed = 2",
                "config.learner.seed: the study's seeds",
            ),
            (
                "split = \"validation\"",
                "split = \"train\"",
                "unknown variant `train`",
            ),
            // A config value out of range names the arm, the seed and the field.
            (
                "collision = \"slide\"",
                "collision = \"slide\"\nmax_linear = -1.0",
                "arm \"slide\", seed 3: sim.max_linear = -1",
            ),
            (
                "collision = \"slide\"",
                "collision = \"slide\"\nbogus = 1",
                "unknown field `bogus`",
            ),
            // The baselines' episodes are the base's: an arm may not change them.
            (
                "collision = \"slide\"",
                "collision = \"slide\"\neval_steps = 99",
                "arm \"slide\" changes sim.eval_steps",
            ),
            (
                "collision = \"slide\"",
                "collision = \"slide\"\n[arm.config.home]\nrooms_max = 11",
                "arm \"slide\" changes [home]",
            ),
        ] {
            let text = defaults.replace(from, to);
            assert_ne!(text, defaults, "{from}");
            let e = study(dir.path(), &text).unwrap_err();
            assert!(e.contains(says), "{to}: {e}");
        }
    }
}
