//! The paper's per-object table: SPL by goal class of an arm with the goal mask (Det) beside
//! the same arm without it, with the difference and its interval.

use std::collections::BTreeSet;

use sacnav_eval::{EpisodeOutcome, EvalReport};
use serde::{Deserialize, Serialize};

use crate::bootstrap::Interval;
use crate::study_file::PaperArm;
use crate::study_table::{interval, spl_difference, spl_of};

/// The name of the row over every goal class.
pub const EVERY_CLASS: &str = "every class";

/// One goal class (or every class) of a [`DetTable`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetRow {
    /// The goal class, or [`EVERY_CLASS`].
    pub group: String,
    /// Its episodes in each evaluation.
    pub episodes: usize,
    /// SPL of the arm with Det.
    pub with_det: Option<Interval>,
    /// SPL of the arm without.
    pub without_det: Option<Interval>,
    /// With minus without, the same floors drawn for both.
    pub difference: Option<Interval>,
    /// What the paper reports with Det.
    pub paper_with_det: Option<f64>,
    /// What the paper reports without.
    pub paper_without_det: Option<f64>,
}

/// One side of a [`DetTable`]: an arm, its evaluations (one a seed) and the paper's figures.
#[derive(Debug, Clone, Copy)]
pub struct DetArm<'a> {
    /// The arm's name.
    pub name: &'a str,
    /// Its evaluations, one a seed, all on the same episodes.
    pub reports: &'a [&'a EvalReport],
    /// What the paper reports for it.
    pub paper: &'a PaperArm,
}

/// SPL by goal class of two arms alike but for the goal mask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetTable {
    /// The arm with Det.
    pub with_det: String,
    /// The arm without.
    pub without_det: String,
    /// The collision mode of the evaluations.
    pub mode: String,
    /// Each goal class in name order, then [`EVERY_CLASS`].
    pub rows: Vec<DetRow>,
}

impl DetTable {
    /// The table of `with` against `without` (evaluated with collisions `mode`); `None`
    /// while either has no evaluation.
    pub fn new(with: DetArm<'_>, without: DetArm<'_>, mode: &str) -> Option<Self> {
        let first = with.reports.first()?;
        without.reports.first()?;
        let classes: BTreeSet<&str> = first
            .outcomes
            .iter()
            .map(|o| o.goal_class.as_str())
            .collect();
        let row = |group: &str,
                   keep: &dyn Fn(&EpisodeOutcome) -> bool,
                   paper: &dyn Fn(&PaperArm) -> Option<f64>| {
            DetRow {
                group: group.into(),
                episodes: first.outcomes.iter().filter(|&o| keep(o)).count(),
                with_det: interval(with.reports, keep, spl_of),
                without_det: interval(without.reports, keep, spl_of),
                difference: spl_difference(with.reports, without.reports, keep),
                paper_with_det: paper(with.paper),
                paper_without_det: paper(without.paper),
            }
        };
        let stuck = mode == sacnav_shared::CollisionMode::Stuck.name();
        let mut rows: Vec<DetRow> = classes
            .iter()
            .map(|&class| {
                row(
                    class,
                    &|o: &EpisodeOutcome| o.goal_class == class,
                    &|p: &PaperArm| stuck.then(|| p.by_class.get(class).copied()).flatten(),
                )
            })
            .collect();
        rows.push(row(
            EVERY_CLASS,
            &|_: &EpisodeOutcome| true,
            &|p: &PaperArm| stuck.then(|| p.stuck.map(|s| s.spl)).flatten(),
        ));
        Some(Self {
            with_det: with.name.into(),
            without_det: without.name.into(),
            mode: mode.into(),
            rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study_file::PaperScore;
    use crate::study_test_report::outcome;

    /// An evaluation of 4 floors × 6 episodes, goal classes alternating bed and sofa, with
    /// SPL `spl(floor, episode)`.
    fn report(spl: impl Fn(u32, u32) -> f32) -> EvalReport {
        let outcomes = (0..4)
            .flat_map(|floor| (0..6).map(move |e| (floor, e)))
            .map(|(floor, e)| {
                let class = if e % 2 == 0 { "bed" } else { "sofa" };
                outcome(7, floor, class, 3.0 + e as f32, spl(floor, e))
            })
            .collect();
        crate::study_test_report::report("learned", None, outcomes)
    }

    #[test]
    fn each_class_sets_the_arm_with_det_beside_the_arm_without() {
        // With Det: beds 1.0 everywhere, sofas 0.5 on floors 0 and 1. Without: beds 0.5 on
        // floors 0..3, sofas 0.5 on floors 0 and 1. Two seeds of each, alike.
        let with = report(|f, e| match (e % 2, f) {
            (0, _) => 1.0,
            (_, 0 | 1) => 0.5,
            _ => 0.0,
        });
        let without = report(|f, e| match (e % 2, f) {
            (0, 0..3) => 0.5,
            (1, 0 | 1) => 0.5,
            _ => 0.0,
        });
        let (w, wo) = ([&with, &with], [&without, &without]);
        let paper_with = PaperArm {
            stuck: Some(PaperScore {
                spl: 0.52,
                sr: None,
            }),
            by_class: [("bed".to_string(), 0.73)].into(),
            ..PaperArm::default()
        };
        let table = DetTable::new(
            DetArm {
                name: "rgbd-lidar-det",
                reports: &w,
                paper: &paper_with,
            },
            DetArm {
                name: "rgbd-lidar",
                reports: &wo,
                paper: &PaperArm::default(),
            },
            "stuck",
        )
        .unwrap();
        let groups: Vec<&str> = table.rows.iter().map(|r| r.group.as_str()).collect();
        assert_eq!(groups, ["bed", "sofa", EVERY_CLASS]);
        let [bed, sofa, every] = &table.rows[..] else {
            panic!("{table:?}")
        };
        assert_eq!((bed.episodes, sofa.episodes, every.episodes), (12, 12, 24));
        let mean = |i: &Option<Interval>| i.unwrap().mean;
        assert_eq!(mean(&bed.with_det), 1.0);
        assert_eq!(mean(&bed.without_det), 0.375);
        assert!((mean(&bed.difference) - 0.625).abs() < 1e-12);
        // Beds are better with Det on every floor: the whole interval is above 0.
        assert!(bed.difference.unwrap().lo > 0.0, "{bed:?}");
        // Sofas are the same with and without: no difference at all.
        assert_eq!(
            sofa.difference,
            Some(Interval {
                mean: 0.0,
                lo: 0.0,
                hi: 0.0
            })
        );
        assert!((mean(&every.difference) - 0.3125).abs() < 1e-12);
        assert_eq!(
            (bed.paper_with_det, bed.paper_without_det),
            (Some(0.73), None)
        );
        assert_eq!(
            (sofa.paper_with_det, every.paper_with_det),
            (None, Some(0.52))
        );
        // Scored with sliding collisions the paper's stuck figures are not set beside them;
        // no table while an arm has no evaluation.
        let other = |without: &[&EvalReport], mode: &str| {
            let with = DetArm {
                name: "a",
                reports: &w,
                paper: &paper_with,
            };
            let without = DetArm {
                name: "b",
                reports: without,
                paper: &PaperArm::default(),
            };
            DetTable::new(with, without, mode)
        };
        let slide = other(&wo, "slide").unwrap();
        assert!(slide.rows.iter().all(|r| r.paper_with_det.is_none()));
        assert_eq!(other(&[], "stuck"), None);
    }
}
