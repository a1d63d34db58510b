//! People's episodes, driven in `sacnav-viewer`'s play mode, beside the policies on the same
//! episodes.

use sacnav_shared::RunDir;

use crate::episode_outcome::EpisodeOutcome;
use crate::metrics::EvalReport;
use crate::report_index::{ReportError, file_names, read_json};

/// The reports of the people who drove `run`'s episodes of `split` with `mode` collisions
/// (`report/human/<split>-<mode>/<rater>.json`), by rater name; none when nobody has.
pub(crate) fn human_reports(
    run: &RunDir,
    split: &str,
    mode: &str,
) -> Result<Vec<EvalReport>, ReportError> {
    let dir = run.human(split, mode);
    let names = file_names(&dir, |n| n.ends_with(".json"))?;
    let mut reports = Vec::with_capacity(names.len());
    for name in names {
        // A file gone since the listing is a rater removed meanwhile: left out.
        if let Some(report) = read_json(&dir.join(name))? {
            reports.push(report);
        }
    }
    Ok(reports)
}

/// Whether `a` and `b` are one episode: the same home, floor, goal and start (to the bit).
fn same_episode(a: &EpisodeOutcome, b: &EpisodeOutcome) -> bool {
    a.home == b.home
        && a.floor == b.floor
        && a.goal_class == b.goal_class
        && a.start_distance.to_bits() == b.start_distance.to_bits()
}

/// One table a rater: their report's row, then each policy of `finals` on the episodes they
/// drove (those of its outcomes that are the same episodes).
pub(crate) fn human_markdown(humans: &[EvalReport], finals: &[EvalReport]) -> String {
    let mut page = String::new();
    for human in humans {
        let who = human.rater.as_deref().unwrap_or("unnamed");
        page.push_str("| policy | episodes | SR | SPL |\n|---|---|---|---|\n");
        page.push_str(&format!(
            "| human: {who} | {} | {:.3} | {:.3} |\n",
            human.episodes, human.sr, human.spl
        ));
        for policy in finals {
            let same: Vec<&EpisodeOutcome> = policy
                .outcomes
                .iter()
                .filter(|o| human.outcomes.iter().any(|h| same_episode(h, o)))
                .collect();
            if same.is_empty() {
                continue;
            }
            let n = same.len() as f64;
            let sr = same.iter().filter(|o| o.success).count() as f64 / n;
            let spl = same.iter().map(|o| f64::from(o.spl)).sum::<f64>() / n;
            page.push_str(&format!(
                "| {}, same episodes | {} | {sr:.3} | {spl:.3} |\n",
                policy.policy,
                same.len()
            ));
        }
        page.push('\n');
    }
    page
}
