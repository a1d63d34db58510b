//! A study's tables: per arm and collision mode the mean over seeds with bootstrap intervals
//! beside the paper's figures, the baselines on the same episodes, SPL by goal class and by
//! start distance; as JSON and Markdown.

use std::collections::BTreeMap;

use sacnav_eval::{EpisodeOutcome, EvalReport};
use serde::{Deserialize, Serialize};

use crate::bootstrap::{INTERVAL_METHOD, Interval, bootstrap};
use crate::run_result::RunResult;
use crate::study::{STUDY_BASELINES, read_report};
use crate::study_file::PaperScore;
use crate::study_layout::StudyLayout;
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
}

/// The outcomes of one evaluation grouped by floor, keeping those `keep` passes.
fn by_floor(
    outcomes: &[EpisodeOutcome],
    keep: impl Fn(&EpisodeOutcome) -> bool,
) -> Vec<Vec<&EpisodeOutcome>> {
    let mut floors: BTreeMap<(u64, u32), Vec<&EpisodeOutcome>> = BTreeMap::new();
    for o in outcomes.iter().filter(|&o| keep(o)) {
        floors.entry(o.floor_key()).or_default().push(o);
    }
    floors.into_values().collect()
}

/// The interval of `value` over the episodes `keep` passes of `reports` (one a seed).
fn interval(
    reports: &[&EvalReport],
    keep: &dyn Fn(&EpisodeOutcome) -> bool,
    value: fn(&EpisodeOutcome) -> f64,
) -> Option<Interval> {
    let seeds: Vec<Vec<Vec<f64>>> = reports
        .iter()
        .map(|r| {
            by_floor(&r.outcomes, keep)
                .into_iter()
                .map(|floor| floor.into_iter().map(value).collect())
                .collect()
        })
        .collect();
    bootstrap(&seeds)
}

fn spl_of(o: &EpisodeOutcome) -> f64 {
    f64::from(o.spl)
}

fn sr_of(o: &EpisodeOutcome) -> f64 {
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
        let mut arms = Vec::new();
        let mut by_class = Vec::new();
        let mut by_distance = Vec::new();
        for (arm, paper) in &plan.arms {
            let done: Vec<&(&crate::PlannedRun, RunResult)> =
                results.iter().filter(|(r, _)| &r.arm == arm).collect();
            for &mode in &plan.eval.collisions {
                let reports: Vec<EvalReport> = done
                    .iter()
                    .filter_map(|(r, _)| read_report(&layout.eval_json(&r.name, mode)))
                    .collect();
                let reports: Vec<&EvalReport> = reports.iter().collect();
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
                });
                if Some(mode) == first_mode {
                    by_class.extend(class_rows(arm, &reports, &paper.by_class));
                    by_distance.extend(distance_rows(arm, &reports));
                }
            }
        }
        let mut baselines = Vec::new();
        for policy in STUDY_BASELINES {
            for &mode in &plan.eval.collisions {
                let Some(report) = read_report(&layout.baseline_json(policy.name(), mode)) else {
                    continue;
                };
                let reports = [&report];
                baselines.push(BaselineRow {
                    policy: policy.name().into(),
                    mode: mode.name().into(),
                    sr: interval(&reports, &all, sr_of),
                    spl: interval(&reports, &all, spl_of),
                    paper: (mode == sacnav_shared::CollisionMode::Stuck)
                        .then(|| plan.paper_baselines.get(policy.name()).copied())
                        .flatten(),
                });
                if Some(mode) == first_mode {
                    by_class.extend(class_rows(policy.name(), &reports, &BTreeMap::new()));
                    by_distance.extend(distance_rows(policy.name(), &reports));
                }
            }
        }
        Self {
            intervals: INTERVAL_METHOD.into(),
            runs_planned: plan.runs.len(),
            runs_done: results.len(),
            arms,
            baselines,
            by_class,
            by_distance,
        }
    }

    /// The tables as Markdown.
    pub fn markdown(&self) -> String {
        let text = |i: &Option<Interval>| i.as_ref().map_or_else(|| "–".into(), Interval::text);
        let paper = |p: Option<f64>| p.map_or_else(|| "–".into(), |v| format!("{v:.2}"));
        let whole = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.0}"));
        let mut md = format!(
            "# Study results\n\n{} of {} runs finished. Each cell: mean {}.\n\n",
            self.runs_done, self.runs_planned, self.intervals
        );
        md.push_str("## Arms\n\n| arm | collisions | seeds | SPL | SR | paper SPL | paper SR | updates | env steps | sampled per stored |\n|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &self.arms {
            let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                r.arm,
                r.mode,
                seeds.join(", "),
                text(&r.spl),
                text(&r.sr),
                paper(r.paper.map(|p| p.spl)),
                paper(r.paper.and_then(|p| p.sr)),
                whole(r.updates),
                whole(r.env_steps),
                r.sampled_per_stored
                    .map_or_else(|| "–".into(), |v| format!("{v:.2}"))
            ));
        }
        md.push_str("\n## Baselines, on the same episodes (intervals over floors)\n\n| policy | collisions | SPL | SR | paper SPL | paper SR |\n|---|---|---|---|---|---|\n");
        for b in &self.baselines {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} |\n",
                b.policy,
                b.mode,
                text(&b.spl),
                text(&b.sr),
                paper(b.paper.map(|p| p.spl)),
                paper(b.paper.and_then(|p| p.sr)),
            ));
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
