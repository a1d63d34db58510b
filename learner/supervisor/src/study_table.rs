//! A study's tables: per arm and collision mode the mean over seeds with bootstrap intervals
//! beside the paper's figures, the baselines on the same episodes, SPL by goal class and by
//! start distance; as JSON and Markdown.

use std::collections::{BTreeMap, BTreeSet};

use sacnav_eval::{EpisodeOutcome, EvalReport};
use serde::{Deserialize, Serialize};

use crate::bootstrap::{
    DIFFERENCE_METHOD, INTERVAL_METHOD, Interval, bootstrap, bootstrap_difference,
};
use crate::run_result::RunResult;
use crate::study::{STUDY_BASELINES, read_report};
use crate::study_det_table::{DetArm, DetTable};
use crate::study_file::PaperScore;
use crate::study_layout::StudyLayout;
use crate::study_people_table::{HUMAN, PeopleTable, Scored};
use crate::study_plan::StudyPlan;

/// One arm with one collision mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmRow {
    /// The arm.
    pub arm: String,
    /// The collision mode of the evaluation.
    pub mode: String,
    /// The seeds with a result.
    pub seeds: Vec<u64>,
    /// Success rate.
    pub sr: Option<Interval>,
    /// SPL.
    pub spl: Option<Interval>,
    /// Mean updates of the checkpoints evaluated (`None` before any run finished).
    pub updates: Option<f64>,
    /// Mean environment steps of the runs.
    pub env_steps: Option<f64>,
    /// Mean over the runs of the steps sampled per step stored (the replay ratio held).
    pub sampled_per_stored: Option<f64>,
    /// What the paper reports.
    pub paper: Option<PaperScore>,
    /// The best arm with this collision mode (highest mean SPL) against this one, on the same
    /// episodes; `None` for the best arm itself and before it has an evaluation.
    #[serde(default)]
    pub best_arm: Option<BestArmDifference>,
}

/// One baseline with one collision mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineRow {
    /// The baseline.
    pub policy: String,
    /// The collision mode.
    pub mode: String,
    /// Success rate (interval over floors).
    pub sr: Option<Interval>,
    /// SPL (interval over floors).
    pub spl: Option<Interval>,
    /// What the paper reports.
    pub paper: Option<PaperScore>,
    /// The best arm with this collision mode (highest mean SPL) against this baseline, on
    /// the same episodes; `None` before an arm has an evaluation.
    #[serde(default)]
    pub best_arm: Option<BestArmDifference>,
}

/// How far the best arm is above another arm or a baseline (Table 1, left, as a difference),
/// with its interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestArmDifference {
    /// The arm.
    pub arm: String,
    /// The arm's SPL minus the other's: one set of floors drawn for both (the same
    /// episodes), each one's seeds drawn with replacement apart.
    pub spl: Option<Interval>,
}

/// SPL of one group of episodes (a goal class, a distance range) for one arm or baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupRow {
    /// The arm or baseline.
    pub policy: String,
    /// The group: a goal class or a start-distance range.
    pub group: String,
    /// Episodes of the group in each evaluation.
    pub episodes: usize,
    /// SPL.
    pub spl: Option<Interval>,
    /// What the paper reports, where it does.
    pub paper_spl: Option<f64>,
}

/// A study's tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyTable {
    /// How the intervals are made.
    pub intervals: String,
    /// The runs planned.
    pub runs_planned: usize,
    /// The runs with a result.
    pub runs_done: usize,
    /// Each arm with each collision mode, in the study's order.
    pub arms: Vec<ArmRow>,
    /// The baselines.
    pub baselines: Vec<BaselineRow>,
    /// SPL by goal class, the study's first collision mode.
    pub by_class: Vec<GroupRow>,
    /// SPL by start distance, the study's first collision mode.
    pub by_distance: Vec<GroupRow>,
    /// SPL by goal class of each arm with the goal mask beside the same arm without it
    /// ([`StudyPlan::det_pairs`]), the study's first collision mode.
    #[serde(default)]
    pub det: Vec<DetTable>,
    /// Table 1, left: what people drove in the viewer, per collision mode they drove, beside
    /// every arm and baseline on the same episodes.
    #[serde(default)]
    pub people: Vec<PeopleTable>,
}

/// The values `value` of the outcomes `keep` passes in `report`, by floor, one entry for each
/// floor of `floors` in its order (empty where the floor has none), so that the entries of
/// several reports line up floor by floor.
fn on_floors(
    report: &EvalReport,
    floors: &BTreeSet<(u64, u32)>,
    keep: &dyn Fn(&EpisodeOutcome) -> bool,
    value: fn(&EpisodeOutcome) -> f64,
) -> Vec<Vec<f64>> {
    let mut by: BTreeMap<(u64, u32), Vec<f64>> = floors.iter().map(|&f| (f, Vec::new())).collect();
    for o in report.outcomes.iter().filter(|&o| keep(o)) {
        by.entry(o.floor_key()).or_default().push(value(o));
    }
    by.into_values().collect()
}

/// The interval of `value` over the episodes `keep` passes of `reports` (one a seed), their
/// floors lined up (every floor with such an episode in any of them).
pub(crate) fn interval(
    reports: &[&EvalReport],
    keep: &dyn Fn(&EpisodeOutcome) -> bool,
    value: fn(&EpisodeOutcome) -> f64,
) -> Option<Interval> {
    let floors: BTreeSet<(u64, u32)> = reports
        .iter()
        .flat_map(|r| r.outcomes.iter())
        .filter(|&o| keep(o))
        .map(EpisodeOutcome::floor_key)
        .collect();
    let seeds: Vec<Vec<Vec<f64>>> = reports
        .iter()
        .map(|r| on_floors(r, &floors, keep, value))
        .collect();
    bootstrap(&seeds)
}

/// SPL of `a`'s evaluations minus `b`'s over the episodes `keep` passes, on the same
/// episodes, their floors lined up (each resample draws one set of floors for both).
pub(crate) fn spl_difference(
    a: &[&EvalReport],
    b: &[&EvalReport],
    keep: &dyn Fn(&EpisodeOutcome) -> bool,
) -> Option<Interval> {
    let floors: BTreeSet<(u64, u32)> = a
        .iter()
        .chain(b)
        .flat_map(|r| r.outcomes.iter().map(EpisodeOutcome::floor_key))
        .collect();
    let side = |reports: &[&EvalReport]| -> Vec<Vec<Vec<f64>>> {
        reports
            .iter()
            .map(|r| on_floors(r, &floors, keep, spl_of))
            .collect()
    };
    bootstrap_difference(&side(a), &side(b))
}

pub(crate) fn spl_of(o: &EpisodeOutcome) -> f64 {
    f64::from(o.spl)
}

pub(crate) fn sr_of(o: &EpisodeOutcome) -> f64 {
    f64::from(u8::from(o.success))
}

fn all(_: &EpisodeOutcome) -> bool {
    true
}

impl StudyTable {
    /// The tables of every finished run of `plan` in `layout` (unfinished runs are left out
    /// and counted).
    pub fn build(plan: &StudyPlan, layout: &StudyLayout) -> Self {
        let results: Vec<(&crate::PlannedRun, RunResult)> = plan
            .runs
            .iter()
            .filter_map(|r| Some((r, RunResult::read(&layout.result_json(&r.name))?)))
            .collect();
        let first_mode = plan.eval.collisions.first().copied();
        let modes = &plan.eval.collisions;
        // Every evaluation, read once: `arm_evals[arm][mode]` (one a finished seed) and
        // `baseline_evals[policy][mode]`, in the plan's orders.
        let arm_evals: Vec<Vec<Vec<EvalReport>>> = plan
            .arms
            .iter()
            .map(|(arm, _)| {
                modes
                    .iter()
                    .map(|&mode| {
                        results
                            .iter()
                            .filter(|(r, _)| &r.arm == arm)
                            .filter_map(|(r, _)| read_report(&layout.eval_json(&r.name, mode)))
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let baseline_evals: Vec<Vec<Option<EvalReport>>> = STUDY_BASELINES
            .iter()
            .map(|policy| {
                modes
                    .iter()
                    .map(|&mode| read_report(&layout.baseline_json(policy.name(), mode)))
                    .collect()
            })
            .collect();
        let paper_baseline = |name: &str, mode: sacnav_shared::CollisionMode| {
            (mode == sacnav_shared::CollisionMode::Stuck)
                .then(|| plan.paper_baselines.get(name).copied())
                .flatten()
        };
        fn refs(reports: &[EvalReport]) -> Vec<&EvalReport> {
            reports.iter().collect()
        }
        let mut arms = Vec::new();
        let mut by_class = Vec::new();
        let mut by_distance = Vec::new();
        for (a, (arm, paper)) in plan.arms.iter().enumerate() {
            let done: Vec<&(&crate::PlannedRun, RunResult)> =
                results.iter().filter(|(r, _)| &r.arm == arm).collect();
            for (m, &mode) in modes.iter().enumerate() {
                let reports = refs(&arm_evals[a][m]);
                arms.push(ArmRow {
                    arm: arm.clone(),
                    mode: mode.name().into(),
                    seeds: done.iter().map(|(r, _)| r.seed).collect(),
                    sr: interval(&reports, &all, sr_of),
                    spl: interval(&reports, &all, spl_of),
                    updates: mean_of(done.iter().map(|(_, d)| d.updates as f64)),
                    env_steps: mean_of(done.iter().map(|(_, d)| d.env_steps as f64)),
                    sampled_per_stored: mean_of(
                        done.iter().filter_map(|(_, d)| d.sampled_per_stored),
                    ),
                    paper: paper.score(mode),
                    best_arm: None,
                });
                if Some(mode) == first_mode {
                    by_class.extend(class_rows(arm, &reports, &paper.by_class));
                    by_distance.extend(distance_rows(arm, &reports));
                }
            }
        }
        let mut det = Vec::new();
        if let Some(mode) = first_mode {
            let arm_of = |arm: &str| plan.arms.iter().position(|(a, _)| a == arm);
            for (with, without) in plan.det_pairs() {
                let (Some(wa), Some(wb)) = (arm_of(&with), arm_of(&without)) else {
                    continue;
                };
                let (a, b) = (refs(&arm_evals[wa][0]), refs(&arm_evals[wb][0]));
                let (pa, pb) = (&plan.arms[wa].1, &plan.arms[wb].1);
                det.extend(DetTable::new(
                    DetArm {
                        name: &with,
                        reports: &a,
                        paper: pa,
                    },
                    DetArm {
                        name: &without,
                        reports: &b,
                        paper: pb,
                    },
                    mode.name(),
                ));
            }
        }
        // Each mode's best arm: the highest mean SPL (the first of equals); `arms` holds arm
        // `a` with mode `m` at `a * modes.len() + m`.
        let best: Vec<Option<usize>> = (0..modes.len())
            .map(|m| {
                let mut best: Option<(usize, f64)> = None;
                for a in 0..plan.arms.len() {
                    if let Some(spl) = arms[a * modes.len() + m].spl.map(|i| i.mean)
                        && best.is_none_or(|(_, top)| spl > top)
                    {
                        best = Some((a, spl));
                    }
                }
                best.map(|(a, _)| a)
            })
            .collect();
        for (i, row) in arms.iter_mut().enumerate() {
            let (a, m) = (i / modes.len(), i % modes.len());
            row.best_arm = best[m].filter(|&b| b != a).map(|b| BestArmDifference {
                arm: plan.arms[b].0.clone(),
                spl: spl_difference(&refs(&arm_evals[b][m]), &refs(&arm_evals[a][m]), &all),
            });
        }
        let mut baselines = Vec::new();
        for (p, policy) in STUDY_BASELINES.iter().enumerate() {
            for (m, &mode) in modes.iter().enumerate() {
                let Some(report) = &baseline_evals[p][m] else {
                    continue;
                };
                let reports = [report];
                baselines.push(BaselineRow {
                    policy: policy.name().into(),
                    mode: mode.name().into(),
                    sr: interval(&reports, &all, sr_of),
                    spl: interval(&reports, &all, spl_of),
                    paper: paper_baseline(policy.name(), mode),
                    best_arm: best[m].map(|a| BestArmDifference {
                        arm: plan.arms[a].0.clone(),
                        spl: spl_difference(&refs(&arm_evals[a][m]), &reports, &all),
                    }),
                });
                if Some(mode) == first_mode {
                    by_class.extend(class_rows(policy.name(), &reports, &BTreeMap::new()));
                    by_distance.extend(distance_rows(policy.name(), &reports));
                }
            }
        }
        let mut people = Vec::new();
        for (m, &mode) in modes.iter().enumerate() {
            let raters = rater_reports(&layout.human(plan.eval.split.name(), mode));
            if raters.is_empty() {
                continue;
            }
            let scored: Vec<(&str, Option<PaperScore>, Vec<&EvalReport>)> = plan
                .arms
                .iter()
                .zip(&arm_evals)
                .map(|((arm, paper), evals)| (arm.as_str(), paper.score(mode), refs(&evals[m])))
                .chain(
                    STUDY_BASELINES
                        .iter()
                        .zip(&baseline_evals)
                        .map(|(policy, evals)| {
                            let name = policy.name();
                            (name, paper_baseline(name, mode), evals[m].iter().collect())
                        }),
                )
                .collect();
            let others: Vec<Scored<'_>> = scored
                .iter()
                .map(|(policy, paper, reports)| Scored {
                    policy,
                    reports,
                    paper: *paper,
                })
                .collect();
            let raters = refs(&raters);
            people.extend(PeopleTable::new(
                mode.name(),
                &raters,
                paper_baseline(HUMAN, mode),
                &others,
            ));
        }
        Self {
            intervals: INTERVAL_METHOD.into(),
            runs_planned: plan.runs.len(),
            runs_done: results.len(),
            arms,
            baselines,
            by_class,
            by_distance,
            det,
            people,
        }
    }

    /// The tables as Markdown.
    pub fn markdown(&self) -> String {
        let text = |i: &Option<Interval>| i.as_ref().map_or_else(|| "–".into(), Interval::text);
        let paper = |p: Option<f64>| p.map_or_else(|| "–".into(), |v| format!("{v:.2}"));
        let whole = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.0}"));
        let best_text = |d: &Option<BestArmDifference>, none: &str| {
            d.as_ref()
                .map_or_else(|| none.into(), |d| format!("{} ({})", text(&d.spl), d.arm))
        };
        let mut md = format!(
            "# Study results\n\n{} of {} runs finished. Each cell: mean {}.\n\n",
            self.runs_done, self.runs_planned, self.intervals
        );
        md.push_str(&format!("## Arms\n\nBest arm minus this: SPL of the collision mode's best arm (highest mean) minus this one's, {DIFFERENCE_METHOD}.\n\n| arm | collisions | seeds | SPL | SR | best arm minus this (SPL) | paper SPL | paper SR | updates | env steps | sampled per stored |\n|---|---|---|---|---|---|---|---|---|---|---|\n"));
        for r in &self.arms {
            let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                r.arm,
                r.mode,
                seeds.join(", "),
                text(&r.spl),
                text(&r.sr),
                best_text(&r.best_arm, "best"),
                paper(r.paper.map(|p| p.spl)),
                paper(r.paper.and_then(|p| p.sr)),
                whole(r.updates),
                whole(r.env_steps),
                r.sampled_per_stored
                    .map_or_else(|| "–".into(), |v| format!("{v:.2}"))
            ));
        }
        md.push_str(&format!("\n## Baselines, on the same episodes (intervals over floors)\n\nBest arm minus this: SPL of the collision mode's best arm (highest mean) minus the baseline's, {DIFFERENCE_METHOD}.\n\n| policy | collisions | SPL | SR | paper SPL | paper SR | best arm minus this (SPL) |\n|---|---|---|---|---|---|---|\n"));
        for b in &self.baselines {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                b.policy,
                b.mode,
                text(&b.spl),
                text(&b.sr),
                paper(b.paper.map(|p| p.spl)),
                paper(b.paper.and_then(|p| p.sr)),
                best_text(&b.best_arm, "–"),
            ));
        }
        for t in &self.people {
            md.push_str(&format!(
                "\n## People, on the episodes they drove ({} collisions)\n\n{} episodes driven in `sacnav-viewer` by {} ({}); every policy is scored on those of them among the study's episodes ({} are not). The human row's interval draws raters as the arms draw seeds.\n\n| policy | SPL | SR | paper SPL | paper SR |\n|---|---|---|---|---|\n",
                t.mode,
                t.episodes,
                match t.raters.len() {
                    1 => "1 rater".to_string(),
                    n => format!("{n} raters"),
                },
                t.raters.join(", "),
                t.unmatched
            ));
            for r in &t.rows {
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} |\n",
                    r.policy,
                    text(&r.spl),
                    text(&r.sr),
                    paper(r.paper.map(|p| p.spl)),
                    paper(r.paper.and_then(|p| p.sr)),
                ));
            }
        }
        for t in &self.det {
            md.push_str(&format!(
                "\n## SPL by goal class, with and without Det\n\n{} beside {}, the same config without the goal mask; {} collisions. Difference: with minus without, {}.\n\n| goal class | episodes | with Det | without Det | difference | paper with | paper without |\n|---|---|---|---|---|---|---|\n",
                t.with_det, t.without_det, t.mode, DIFFERENCE_METHOD
            ));
            for r in &t.rows {
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} | {} | {} |\n",
                    r.group,
                    r.episodes,
                    text(&r.with_det),
                    text(&r.without_det),
                    text(&r.difference),
                    paper(r.paper_with_det),
                    paper(r.paper_without_det)
                ));
            }
        }
        for (title, rows) in [
            ("SPL by goal class", &self.by_class),
            ("SPL by start distance (m)", &self.by_distance),
        ] {
            md.push_str(&format!(
                "\n## {title}\n\n| policy | group | episodes | SPL | paper SPL |\n|---|---|---|---|---|\n"
            ));
            for g in rows {
                md.push_str(&format!(
                    "| {} | {} | {} | {} | {} |\n",
                    g.policy,
                    g.group,
                    g.episodes,
                    text(&g.spl),
                    paper(g.paper_spl)
                ));
            }
        }
        md
    }
}

/// The raters' reports in `dir` (`<rater>.json`, policy `human`), in name order; a file that
/// is not one is named in a warning and left out.
pub(crate) fn rater_reports(dir: &std::path::Path) -> Vec<EvalReport> {
    rater_files(dir).into_iter().map(|(_, r)| r).collect()
}

/// [`rater_reports`] with the file each is read from.
pub(crate) fn rater_files(dir: &std::path::Path) -> Vec<(std::path::PathBuf, EvalReport)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<std::path::PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .filter_map(|path| match read_report(&path) {
            Some(r) if r.policy == HUMAN && r.rater.is_some() => Some((path, r)),
            _ => {
                tracing::warn!(
                    "{} is not a rater's report (policy human with a rater); left out",
                    path.display()
                );
                None
            }
        })
        .collect()
}

/// The mean of `values`; `None` for none.
fn mean_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// SPL per goal class of `policy`'s evaluations, with the paper's where given.
fn class_rows(
    policy: &str,
    reports: &[&EvalReport],
    paper: &BTreeMap<String, f64>,
) -> Vec<GroupRow> {
    let Some(first) = reports.first() else {
        return Vec::new();
    };
    let mut classes: Vec<&str> = first
        .outcomes
        .iter()
        .map(|o| o.goal_class.as_str())
        .collect();
    classes.sort_unstable();
    classes.dedup();
    classes
        .into_iter()
        .map(|class| GroupRow {
            policy: policy.into(),
            group: class.into(),
            episodes: first
                .outcomes
                .iter()
                .filter(|o| o.goal_class == class)
                .count(),
            spl: interval(reports, &|o: &EpisodeOutcome| o.goal_class == class, spl_of),
            paper_spl: paper.get(class).copied(),
        })
        .collect()
}

/// SPL per start-distance range of `policy`'s evaluations.
fn distance_rows(policy: &str, reports: &[&EvalReport]) -> Vec<GroupRow> {
    let Some(first) = reports.first() else {
        return Vec::new();
    };
    EvalReport::distance_ranges()
        .into_iter()
        .map(|range| {
            let keep =
                move |o: &EpisodeOutcome| EvalReport::distance_range(o.start_distance) == range;
            GroupRow {
                policy: policy.into(),
                group: range.into(),
                episodes: first.outcomes.iter().filter(|&o| keep(o)).count(),
                spl: interval(reports, &keep, spl_of),
                paper_spl: None,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study_det_table::EVERY_CLASS;
    use crate::study_file::StudyFile;
    use crate::study_test_report::{outcome, report};
    use sacnav_shared::CollisionMode;

    const STUDY: &str = r#"
seeds = [0, 1]
[budget]
updates = 10
[eval]
split = "test"
episodes = 24
collisions = ["stuck"]
[[arm]]
name = "rgbd-lidar-det"
config.learner.modalities = ["rgb", "depth", "lidar", "mask"]
paper.stuck = { spl = 0.52, sr = 0.66 }
paper.by_class = { bed = 0.73 }
[[arm]]
name = "rgbd-lidar"
config.learner.modalities = ["rgb", "depth", "lidar"]
paper.stuck = { spl = 0.28 }
paper.by_class = { bed = 0.40 }
[paper_baselines]
human = { spl = 0.80, sr = 0.86 }
tgt = { spl = 0.32, sr = 0.50 }
"#;

    /// 3 floors × 4 episodes (bed, sofa, bed, sofa): SPL `spl(floor, episode)`.
    fn outcomes(spl: impl Fn(u32, u32) -> f32) -> Vec<EpisodeOutcome> {
        (0..3)
            .flat_map(|f| (0..4).map(move |e| (f, e)))
            .map(|(f, e)| {
                let class = if e % 2 == 0 { "bed" } else { "sofa" };
                outcome(11, f, class, 1.0 + e as f32, spl(f, e))
            })
            .collect()
    }

    fn write(path: &std::path::Path, value: &impl Serialize) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, serde_json::to_vec(value).unwrap()).unwrap();
    }

    #[test]
    fn the_tables_pair_det_arms_and_set_people_beside_the_policies() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("study.toml");
        let file = StudyFile::from_toml(STUDY, &path).unwrap();
        let plan = StudyPlan::new(&file, &path).unwrap();
        let layout = StudyLayout::new(dir.path().join("runs"), dir.path().join("results"));
        // With Det every bed is reached (SPL 0.9), without it none; sofas 0.5 in both.
        for run in &plan.runs {
            let det = run.arm == "rgbd-lidar-det";
            let outcomes = outcomes(|_, e| match (e % 2, det) {
                (0, true) => 0.9,
                (0, false) => 0.0,
                _ => 0.5,
            });
            write(
                &layout.eval_json(&run.name, CollisionMode::Stuck),
                &report("learned", None, outcomes),
            );
            write(
                &layout.result_json(&run.name),
                &RunResult {
                    name: run.name.clone(),
                    arm: run.arm.clone(),
                    seed: run.seed,
                    updates: 10,
                    env_steps: 100,
                    train_seconds: 1.0,
                    sampled_per_stored: Some(4.0),
                    checkpoint: "ckpt-000000000010".into(),
                    evals: BTreeMap::new(),
                    finished_unix_s: 0.0,
                },
            );
        }
        write(
            &layout.baseline_json("tgt", CollisionMode::Stuck),
            &report("tgt", None, outcomes(|f, _| if f == 0 { 0.6 } else { 0.0 })),
        );
        // A rater drove the first two episodes of floor 0, SPL 1.0 and 0.7.
        let driven = vec![
            outcome(11, 0, "bed", 1.0, 1.0),
            outcome(11, 0, "sofa", 2.0, 0.7),
        ];
        let human = layout.human("test", CollisionMode::Stuck);
        write(&human.join("ann.json"), &report(HUMAN, Some("ann"), driven));
        // Not a rater's: named in a warning, left out.
        write(&human.join("tgt.json"), &report("tgt", None, Vec::new()));

        let table = StudyTable::build(&plan, &layout);
        assert_eq!(table.runs_done, 4);
        // Table 1, left: the best arm (0.7 on every floor) against TGT (0.6 on one floor of
        // three, 0 on the others), on the same floors: 0.5, and never under 0.1 or over 0.7
        // whichever floors are drawn.
        // The arm without Det (beds 0, sofas 0.5: 0.25 a floor) against the best: 0.45 on
        // every draw of floors; the best arm's own row has no difference.
        let arm = |name: &str| table.arms.iter().find(|r| r.arm == name).unwrap();
        assert_eq!(arm("rgbd-lidar-det").best_arm, None);
        let below = arm("rgbd-lidar").best_arm.as_ref().unwrap();
        assert_eq!(below.arm, "rgbd-lidar-det");
        let d = below.spl.unwrap();
        assert!(
            (d.mean - 0.45).abs() < 1e-6 && (d.hi - d.lo).abs() < 1e-6,
            "{d:?}"
        );
        let tgt = table.baselines.iter().find(|b| b.policy == "tgt").unwrap();
        let best = tgt.best_arm.as_ref().unwrap();
        assert_eq!(best.arm, "rgbd-lidar-det");
        let d = best.spl.unwrap();
        assert!((d.mean - 0.5).abs() < 1e-6, "{d:?}");
        assert!(
            d.lo >= 0.1 - 1e-6 && d.hi <= 0.7 + 1e-6 && d.lo < d.hi,
            "{d:?}"
        );
        let [det] = &table.det[..] else {
            panic!("{:?}", table.det)
        };
        assert_eq!(
            (det.with_det.as_str(), det.without_det.as_str()),
            ("rgbd-lidar-det", "rgbd-lidar")
        );
        let row = |group: &str| det.rows.iter().find(|r| r.group == group).unwrap();
        let bed = row("bed");
        assert!((bed.difference.unwrap().mean - 0.9).abs() < 1e-6, "{bed:?}");
        assert_eq!(
            (bed.paper_with_det, bed.paper_without_det),
            (Some(0.73), Some(0.40))
        );
        assert_eq!(row("sofa").difference.unwrap().mean, 0.0);
        let every = row(EVERY_CLASS);
        assert_eq!(every.episodes, 12);
        assert_eq!(
            (every.paper_with_det, every.paper_without_det),
            (Some(0.52), Some(0.28))
        );
        // The "with" column is the by-class table's figure.
        let by_class = table
            .by_class
            .iter()
            .find(|g| g.policy == "rgbd-lidar-det" && g.group == "bed")
            .unwrap();
        assert_eq!(by_class.spl, bed.with_det);

        let [people] = &table.people[..] else {
            panic!("{:?}", table.people)
        };
        assert_eq!(
            (people.mode.as_str(), people.raters.clone()),
            ("stuck", vec!["ann".to_string()])
        );
        assert_eq!((people.episodes, people.unmatched), (2, 0));
        let policies: Vec<&str> = people.rows.iter().map(|r| r.policy.as_str()).collect();
        assert_eq!(
            policies,
            [
                HUMAN,
                "rgbd-lidar-det",
                "rgbd-lidar",
                "random",
                "roomba",
                "tgt",
                "oracle"
            ]
        );
        let spl = |p: &str| people.rows.iter().find(|r| r.policy == p).unwrap().spl;
        assert!((spl(HUMAN).unwrap().mean - 0.85).abs() < 1e-6);
        assert!((spl("rgbd-lidar-det").unwrap().mean - 0.7).abs() < 1e-6);
        assert!((spl("rgbd-lidar").unwrap().mean - 0.25).abs() < 1e-6);
        assert!((spl("tgt").unwrap().mean - 0.6).abs() < 1e-6);
        assert_eq!(spl("oracle"), None);
        assert_eq!(people.rows[0].paper.map(|p| p.spl), Some(0.80));

        let md = table.markdown();
        assert!(
            md.contains("## SPL by goal class, with and without Det"),
            "{md}"
        );
        assert!(md.contains("| every class | 12 |"), "{md}");
        assert!(md.contains("| 1.000 [1.000, 1.000] | best |"), "{md}");
        assert!(
            md.contains(&format!("| {} (rgbd-lidar-det) |", d.text())),
            "{md}"
        );
        assert!(
            md.contains("## People, on the episodes they drove (stuck collisions)"),
            "{md}"
        );
        assert!(
            md.contains("2 episodes driven in `sacnav-viewer` by 1 rater (ann)"),
            "{md}"
        );
        // One rater on one floor: no spread to draw.
        assert!(
            md.contains("| human | 0.850 [0.850, 0.850] | 1.000 [1.000, 1.000] | 0.80 | 0.86 |"),
            "{md}"
        );
        // The JSON reads back (its floats within serde_json's parsing, not to the bit).
        let json = serde_json::to_string(&table).unwrap();
        let back: StudyTable = serde_json::from_str(&json).unwrap();
        assert_eq!((back.det.len(), back.people.len()), (1, 1));
        assert_eq!(back.det[0].rows.len(), 3);
        assert_eq!(back.people[0].rows.len(), 7);
    }
}
