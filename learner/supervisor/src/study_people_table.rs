//! Table 1, left, on the episodes people drove: the raters' SPL and SR beside each arm's and
//! baseline's on those same episodes.

use std::collections::BTreeSet;

use sacnav_eval::{EpisodeOutcome, EvalReport};
use serde::{Deserialize, Serialize};

use crate::bootstrap::Interval;
use crate::study_file::PaperScore;
use crate::study_table::{interval, spl_of, sr_of};

/// The row of the people themselves.
pub const HUMAN: &str = "human";

/// One policy (or the raters) on the raters' episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeopleRow {
    /// [`HUMAN`], an arm or a baseline.
    pub policy: String,
    /// Success rate.
    pub sr: Option<Interval>,
    /// SPL.
    pub spl: Option<Interval>,
    /// What the paper reports.
    pub paper: Option<PaperScore>,
}

/// A policy's evaluations to set beside the raters' (one a seed).
#[derive(Debug, Clone, Copy)]
pub struct Scored<'a> {
    /// The arm or baseline.
    pub policy: &'a str,
    /// Its evaluations, on the study's episodes.
    pub reports: &'a [&'a EvalReport],
    /// What the paper reports for it.
    pub paper: Option<PaperScore>,
}

/// What people drove in the viewer with one collision mode, and every policy on the same
/// episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeopleTable {
    /// The collision mode.
    pub mode: String,
    /// The raters, in name order.
    pub raters: Vec<String>,
    /// Episodes driven, all raters together.
    pub episodes: usize,
    /// Of those, the episodes not among the study's evaluation episodes (scored in the human
    /// row, not in the policies').
    pub unmatched: usize,
    /// [`HUMAN`] first (raters drawn as seeds are, then their floors), then each policy on
    /// the episodes the raters drove.
    pub rows: Vec<PeopleRow>,
}

/// An episode, as the same episode is found in another evaluation: the floor, the goal and
/// the start distance's bits.
type EpisodeKey = (u64, u32, String, u32);

fn key(o: &EpisodeOutcome) -> EpisodeKey {
    (
        o.home,
        o.floor,
        o.goal_class.clone(),
        o.start_distance.to_bits(),
    )
}

impl PeopleTable {
    /// The raters' reports `raters` (one a rater, collisions `mode`) beside `others`; `None`
    /// without a rater's episode.
    pub fn new(
        mode: &str,
        raters: &[&EvalReport],
        paper: Option<PaperScore>,
        others: &[Scored<'_>],
    ) -> Option<Self> {
        let driven: BTreeSet<EpisodeKey> = raters
            .iter()
            .flat_map(|r| r.outcomes.iter().map(key))
            .collect();
        if driven.is_empty() {
            return None;
        }
        let episodes = raters.iter().map(|r| r.outcomes.len()).sum();
        let known: BTreeSet<EpisodeKey> = others
            .iter()
            .flat_map(|s| s.reports.first())
            .take(1)
            .flat_map(|r| r.outcomes.iter().map(key))
            .collect();
        let unmatched = if known.is_empty() {
            0
        } else {
            raters
                .iter()
                .flat_map(|r| r.outcomes.iter())
                .filter(|&o| !known.contains(&key(o)))
                .count()
        };
        let all = |_: &EpisodeOutcome| true;
        let mut rows = vec![PeopleRow {
            policy: HUMAN.into(),
            sr: interval(raters, &all, sr_of),
            spl: interval(raters, &all, spl_of),
            paper,
        }];
        let on_driven = |o: &EpisodeOutcome| driven.contains(&key(o));
        for s in others {
            rows.push(PeopleRow {
                policy: s.policy.into(),
                sr: interval(s.reports, &on_driven, sr_of),
                spl: interval(s.reports, &on_driven, spl_of),
                paper: s.paper,
            });
        }
        let mut names: Vec<String> = raters.iter().filter_map(|r| r.rater.clone()).collect();
        names.sort_unstable();
        names.dedup();
        Some(Self {
            mode: mode.into(),
            raters: names,
            episodes,
            unmatched,
            rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study_test_report::outcome;

    /// A report of `policy` over `episodes` (floor, distance, spl) of home 5, goal bed.
    fn report(policy: &str, rater: Option<&str>, episodes: &[(u32, f32, f32)]) -> EvalReport {
        let outcomes = episodes
            .iter()
            .map(|&(floor, distance, spl)| outcome(5, floor, "bed", distance, spl))
            .collect();
        crate::study_test_report::report(policy, rater, outcomes)
    }

    #[test]
    fn policies_are_scored_on_the_episodes_the_raters_drove() {
        // The study's episodes: 3 floors × 2 distances. The raters drove 2 of them, and
        // one the study does not have.
        let study: Vec<(u32, f32, f32)> = (0..3)
            .flat_map(|f| [(f, 2.0, 0.0), (f, 7.5, 0.4)])
            .collect();
        let tgt = report("tgt", None, &study);
        let ann = report("human", Some("ann"), &[(0, 2.0, 0.9), (1, 7.5, 0.7)]);
        let bo = report("human", Some("bo"), &[(0, 2.0, 0.5), (2, 9.0, 0.0)]);
        let paper = Some(PaperScore {
            spl: 0.80,
            sr: Some(0.86),
        });
        let tgt_reports = [&tgt];
        let table = PeopleTable::new(
            "stuck",
            &[&bo, &ann],
            paper,
            &[Scored {
                policy: "tgt",
                reports: &tgt_reports,
                paper: None,
            }],
        )
        .unwrap();
        assert_eq!(table.raters, ["ann", "bo"]);
        assert_eq!((table.episodes, table.unmatched), (4, 1));
        let [human, tgt_row] = &table.rows[..] else {
            panic!("{table:?}")
        };
        assert_eq!(human.policy, HUMAN);
        assert_eq!(human.paper, paper);
        // Raters as seeds: the mean of ann's 0.8 and bo's 0.25.
        let spl = human.spl.unwrap();
        assert!((spl.mean - (0.8 + 0.25) / 2.0).abs() < 1e-6, "{spl:?}");
        assert!((human.sr.unwrap().mean - 0.75).abs() < 1e-12);
        // TGT on the two driven episodes it has: SPL 0.0 on (0, 2.0), 0.4 on (1, 7.5).
        assert_eq!(tgt_row.policy, "tgt");
        assert!(
            (tgt_row.spl.unwrap().mean - 0.2).abs() < 1e-6,
            "{tgt_row:?}"
        );
        assert_eq!(tgt_row.sr.unwrap().mean, 0.5);
        // Nobody drove: no table.
        assert_eq!(PeopleTable::new("stuck", &[], paper, &[]), None);
    }
}
