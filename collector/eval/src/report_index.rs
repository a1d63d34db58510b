//! The page of a training run's report: the learning curve, the final table, the held-out
//! evaluations and the learned policy's episodes.

use std::path::{Path, PathBuf};

use sacnav_shared::RunDir;

use crate::curve_png::{CurvePngError, write_curve_png};
use crate::final_evaluation::final_markdown;
use crate::final_report::FinalReport;
use crate::held_out::HeldOutPoint;
use crate::human_rows::{human_markdown, human_reports};
use crate::json_lines::{JsonLinesError, read_json_lines};
use crate::time_to_sr::TimeToSr;
use crate::train_progress::{ProgressSample, run_start_unix_s};

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The progress or held-out file could not be read.
    #[error(transparent)]
    Lines(#[from] JsonLinesError),
    /// The final evaluation's file could not be read.
    #[error("{path}: {reason}")]
    Final {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The curve could not be drawn.
    #[error(transparent)]
    Curve(#[from] CurvePngError),
    /// A file could not be written or a directory listed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// What a report was made of.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// Progress samples drawn.
    pub progress_samples: usize,
    /// Held-out evaluations drawn.
    pub held_out_points: usize,
    /// Policies in the final table (0 before the final evaluation).
    pub final_policies: usize,
    /// Episode pictures shown.
    pub pictures: usize,
    /// Episode videos shown.
    pub videos: usize,
    /// People whose episodes are shown beside the final table.
    pub raters: usize,
}

/// Draws `report/curve.png` from the run's progress and held-out files and writes
/// `report/index.md`, which shows the curve, the final table (from `report/final.json`, if
/// the final evaluation has been made), when the held-out success rate first reached 0.3, 0.5
/// and 0.6, every held-out evaluation and the learned policy's episode videos and pictures;
/// and the episodes people drove in `sacnav-viewer` on the final table's split and mode,
/// beside the policies on the same episodes.
pub fn write_report(run: &RunDir) -> Result<ReportSummary, ReportError> {
    let io = |path: PathBuf| move |source| ReportError::Io { path, source };
    let progress: Vec<ProgressSample> = read_json_lines(&run.progress_file())?;
    let mut held_out: Vec<HeldOutPoint> = read_json_lines(&run.heldout_file())?;
    held_out.sort_by(|a, b| a.unix_s.total_cmp(&b.unix_s));
    let finals = read_final(run)?.map_or_else(Vec::new, |f| f.reports);
    std::fs::create_dir_all(run.report()).map_err(io(run.report()))?;
    write_curve_png(&progress, &held_out, &run.curve_png())?;

    let t0 = report_start_unix_s(&progress, &held_out);
    let name = run.root().file_name().map_or_else(
        || run.root().display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let mut page = format!("# Training report: {name}\n\n");
    if let Some(last) = progress.last() {
        page.push_str(&format!(
            "{:.1} minutes of training: {} environment steps, {} learner updates, {} collection episodes (the collectors' last 100: success {:.0} %, mean return {:.2}).\n\n",
            (last.unix_s - t0) / 60.0,
            last.frames,
            last.updates,
            last.episodes,
            100.0 * last.recent_success_rate,
            last.recent_mean_return
        ));
    }
    page.push_str("![learning curve](curve.png)\n\n");
    match finals.first() {
        Some(first) => page.push_str(&format!(
            "## Final evaluation\n\nEvery policy on the same {} episodes of the {} split ([final.json](final.json), [final.md](final.md)). `learned` is the checkpoint that scored best on the held-out evaluations below (kept in `best/`), `learned-last` the last one where that is another.\n\n{}\n",
            first.episodes,
            first.split,
            final_markdown(&finals)
        )),
        None => page.push_str("## Final evaluation\n\nNot made yet.\n\n"),
    }
    let humans = match finals.first() {
        Some(first) => human_reports(run, &first.split, &first.mode)?,
        None => Vec::new(),
    };
    if !humans.is_empty() {
        page.push_str(&format!(
            "## People\n\nThe episodes people drove in `sacnav-viewer`'s play mode (W, A, D on the camera view; [human/](human/)), each rater beside every policy of the final table on the same episodes (matched by home, floor, goal and start).\n\n{}",
            human_markdown(&humans, &finals)
        ));
    }
    page.push_str(&format!(
        "## Time to a held-out success rate\n\nThe first held-out evaluation at or above each rate; minutes from the start of the run.\n\n{}\n",
        TimeToSr::markdown(&TimeToSr::of_run(&held_out, t0))
    ));
    page.push_str("## Held-out evaluations while training\n\n");
    if held_out.is_empty() {
        page.push_str("None yet.\n\n");
    } else {
        page.push_str(&format!(
            "The learned policy of the newest checkpoint on the {} split ([heldout.jsonl](heldout.jsonl)); best: the best so far when it was made.\n\n| learner update | environment steps | minutes | episodes | SR | SPL | best |\n|---|---|---|---|---|---|---|\n",
            held_out[0].report.split
        ));
        for p in &held_out {
            page.push_str(&format!(
                "| {} | {} | {:.1} | {} | {:.3} | {:.3} | {} |\n",
                p.updates,
                p.frames,
                (p.unix_s - t0) / 60.0,
                p.report.episodes,
                p.sr,
                p.spl,
                if p.best { "yes" } else { "" }
            ));
        }
        page.push('\n');
    }
    let videos = episode_files(run, ".gif")?;
    if !videos.is_empty() {
        page.push_str("## The learned policy's final episodes, step by step\n\nWhat the robot sees (its camera and the goal mask it is given), its LiDAR scan and the map with the path so far, with the step, reward, return, distance left and collisions; the outcome on the last frame.\n\n");
        for v in &videos {
            page.push_str(&format!("![{v}](episodes/{v})\n"));
        }
        page.push('\n');
    }
    let pictures = episode_files(run, ".png")?;
    if !pictures.is_empty() {
        page.push_str("## The learned policy's final episodes\n\nEach with its outcome in [episodes/index.md](episodes/index.md): the path coloured from blue (start) to red, collisions as crosses, the goal's objects outlined in magenta.\n\n");
        for p in &pictures {
            page.push_str(&format!("![{p}](episodes/{p})\n"));
        }
    }
    std::fs::write(run.report_index(), page).map_err(io(run.report_index()))?;
    Ok(ReportSummary {
        progress_samples: progress.len(),
        held_out_points: held_out.len(),
        final_policies: finals.len(),
        pictures: pictures.len(),
        videos: videos.len(),
        raters: humans.len(),
    })
}

/// Where the wall-time axis of a run's report starts: its first progress sample or held-out
/// evaluation.
pub(crate) fn report_start_unix_s(progress: &[ProgressSample], held_out: &[HeldOutPoint]) -> f64 {
    run_start_unix_s(
        progress
            .iter()
            .map(|p| p.unix_s)
            .chain(held_out.iter().map(|p| p.unix_s)),
    )
}

fn read_final(run: &RunDir) -> Result<Option<FinalReport>, ReportError> {
    read_json(&run.final_json())
}

/// The JSON file `path` as a `T`; `None` when there is no such file.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(
    path: &Path,
) -> Result<Option<T>, ReportError> {
    let failed = |reason: String| ReportError::Final {
        path: path.to_path_buf(),
        reason,
    };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(failed(e.to_string())),
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| failed(e.to_string()))
}

/// The names of the files in `dir` that `keep` keeps, sorted; none when there is no `dir`.
pub(crate) fn file_names(
    dir: &Path,
    keep: impl Fn(&str) -> bool,
) -> Result<Vec<String>, ReportError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(ReportError::Io {
                path: dir.to_path_buf(),
                source,
            });
        }
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| keep(n))
        .collect();
    names.sort();
    Ok(names)
}

/// The episode files in `report/episodes` whose names end with `ext`, by name.
fn episode_files(run: &RunDir, ext: &str) -> Result<Vec<String>, ReportError> {
    file_names(&run.report_episodes(), |n| {
        n.starts_with("episode-") && n.ends_with(ext)
    })
}
