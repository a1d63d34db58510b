//! The final evaluation of a training run: the learned policy and every baseline on the same
//! held-out episodes.

use std::path::{Path, PathBuf};

use sacnav_shared::{CheckpointDir, Config, RunDir, latest_checkpoint};
use sacnav_sim::home::Split;

use crate::episode_pages::{EpisodePagesError, write_episode_pages};
use crate::episode_video::{EpisodeVideoError, write_episode_videos};
use crate::final_report::FinalReport;
use crate::held_out::{HeldOutError, HeldOutPoint, load_policy, newest_checkpoint};
use crate::json_lines::{JsonLinesError, read_json_lines};
use crate::metrics::EvalReport;
use crate::report_index::report_start_unix_s;
use crate::runner::{EvalError, EvalPolicyName, run_eval, run_eval_learned};
use crate::time_to_sr::TimeToSr;
use crate::train_progress::ProgressSample;
use sacnav_sim::episode_set;

/// The baselines of the final table, in its order (after the learned policy).
pub const FINAL_POLICIES: [EvalPolicyName; 4] = [
    EvalPolicyName::Random,
    EvalPolicyName::Roomba,
    EvalPolicyName::Tgt,
    EvalPolicyName::Oracle,
];

/// Why the final evaluation could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum FinalEvaluationError {
    /// The learned policy's checkpoint could not be found or loaded.
    #[error(transparent)]
    Checkpoint(#[from] HeldOutError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// A report file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The reports could not be encoded.
    #[error("encoding the reports: {0}")]
    Encode(#[from] serde_json::Error),
    /// The episode pictures could not be written.
    #[error(transparent)]
    Pages(#[from] EpisodePagesError),
    /// The episode videos could not be written.
    #[error(transparent)]
    Videos(#[from] EpisodeVideoError),
    /// The run's progress or held-out evaluations could not be read.
    #[error(transparent)]
    Lines(#[from] JsonLinesError),
}

/// Evaluates the learned policy and the baselines ([`FINAL_POLICIES`]) on
/// `episodes_per_floor` episodes of every floor of `split`, on `threads` threads. The learned
/// policy is the checkpoint that scored best on the held-out evaluations
/// (`report/best/`, see [`HeldOutPoint::keep_if_best`](crate::HeldOutPoint::keep_if_best)),
/// or the newest complete one where there were none; when the newest is another one, it is
/// evaluated too, as `learned-last`. Writes `report/final.json` (a [`FinalReport`]: the
/// reports, each as `sacnav-eval --json` writes it, and when the held-out success rate first
/// reached each of [`SR_THRESHOLDS`](crate::SR_THRESHOLDS)), `report/final.md`, and pictures
/// of the learned policy's first `pictures` episodes and videos of its first `videos`
/// ([`write_episode_videos`]) in `report/episodes/`.
pub fn final_evaluation(
    run: &RunDir,
    config: &Config,
    split: Split,
    episodes_per_floor: usize,
    threads: usize,
    pictures: usize,
    videos: usize,
) -> Result<FinalReport, FinalEvaluationError> {
    let newest = newest_checkpoint(run)?;
    let best = latest_checkpoint(&run.best_checkpoints()).map_err(HeldOutError::from)?;
    let updates = |c: &Path| CheckpointDir::new(c).updates();
    let mut learned = vec![("learned", best.clone().unwrap_or_else(|| newest.clone()))];
    if let Some(b) = &best
        && updates(b) != updates(&newest)
    {
        learned.push(("learned-last", newest.clone()));
    }
    let specs = episode_set(split, episodes_per_floor, &config.home);
    if specs.is_empty() {
        return Err(HeldOutError::NoEpisodes(episodes_per_floor).into());
    }
    let mode = config.sim.collision.name();
    let mut reports = Vec::with_capacity(FINAL_POLICIES.len() + 1);
    for (name, ckpt) in &learned {
        let record = load_policy(config, ckpt)?;
        let results = run_eval_learned(config, &record, &specs, threads)?;
        let report = EvalReport::new(name, split.name(), mode, &results);
        if reports.is_empty() {
            let shown = &specs[..videos.min(specs.len())];
            let dir = run.report_episodes();
            let weights = Some((record.as_slice(), &[][..]));
            write_episode_videos(
                config,
                EvalPolicyName::Learned,
                weights,
                shown,
                &dir,
                threads,
            )?;
            let title = format!(
                "The learned policy of {} on the {} split ({mode} mode)",
                ckpt.display(),
                split.name()
            );
            write_episode_pages(
                &run.report_episodes(),
                &title,
                &report.markdown(),
                &results,
                pictures.max(videos),
                &config.home,
            )?;
        }
        reports.push(report);
    }
    for policy in FINAL_POLICIES {
        let results = run_eval(config, policy, &specs, threads)?;
        reports.push(EvalReport::new(policy.name(), split.name(), mode, &results));
    }
    let write = |path: PathBuf, text: String| {
        std::fs::write(&path, text).map_err(|source| FinalEvaluationError::Io { path, source })
    };
    let final_report = FinalReport {
        time_to_sr: time_to_sr(run)?,
        reports,
    };
    write(
        run.final_json(),
        serde_json::to_string_pretty(&final_report)?,
    )?;
    write(run.final_md(), final_report.markdown())?;
    Ok(final_report)
}

/// When the held-out success rate of the run in `run` first reached each threshold, from its
/// held-out evaluations and progress samples.
fn time_to_sr(run: &RunDir) -> Result<Vec<TimeToSr>, JsonLinesError> {
    let progress: Vec<ProgressSample> = read_json_lines(&run.progress_file())?;
    let held_out: Vec<HeldOutPoint> = read_json_lines(&run.heldout_file())?;
    Ok(TimeToSr::of_run(
        &held_out,
        report_start_unix_s(&progress, &held_out),
    ))
}

/// The final table: one row per policy, then the first report's (the learned policy's) rows by
/// goal class and start distance.
pub fn final_markdown(reports: &[EvalReport]) -> String {
    let mut t = String::from(EvalReport::SUMMARY_HEADER);
    for r in reports {
        t.push_str(&r.summary_row());
    }
    if let Some(first) = reports.first() {
        t.push_str(&format!(
            "\n{} by goal class and start distance:\n\n{}",
            first.policy,
            first.breakdown_markdown()
        ));
    }
    t
}
