//! The episodes people drove: appended as each ends, a report rewritten after it.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use sacnav_eval::{EpisodeResult, EvalReport, JsonLinesError, read_json_lines};
use sacnav_shared::RunDir;
use serde::{Deserialize, Serialize};

/// The policy name of a person's episodes in reports.
pub const HUMAN_POLICY: &str = "human";

/// One episode a person finished: its result as an evaluation scores it, who drove and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HumanEpisode {
    /// Who drove.
    pub rater: String,
    /// When it ended, seconds since the Unix epoch.
    pub finished_unix_s: f64,
    /// The keys pressed, in order (`w`, `a`, `d`), one a step.
    pub keys: String,
    /// The episode, scored by the rule and metrics of every policy.
    #[serde(flatten)]
    pub result: EpisodeResult,
}

/// Why a person's episode could not be saved or read back.
#[derive(Debug, thiserror::Error)]
pub enum HumanLogError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The results file could not be read.
    #[error(transparent)]
    Lines(#[from] JsonLinesError),
    /// A line or the report could not be encoded.
    #[error("encoding {path}: {source}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

/// The people's episodes of one run, split and collision mode
/// ([`RunDir::human`]): per rater a results file, one [`HumanEpisode`] a line, and a report
/// in `sacnav-eval --json`'s schema with policy [`HUMAN_POLICY`] and the rater's name.
///
/// An episode is on disk (written whole and synced) before the page is told it ended; a
/// last line cut short by a crash is left out when read and cut off before the next append.
#[derive(Debug)]
pub struct HumanLog {
    run: RunDir,
    split: String,
    mode: String,
    lock: Mutex<()>,
}

impl HumanLog {
    /// The log of `run`'s episodes on `split` with `mode` collisions.
    pub fn new(run: RunDir, split: &str, mode: &str) -> Self {
        Self {
            run,
            split: split.to_string(),
            mode: mode.to_string(),
            lock: Mutex::new(()),
        }
    }

    /// The results file of `rater`.
    pub fn results_file(&self, rater: &str) -> PathBuf {
        self.run.human_results(&self.split, &self.mode, rater)
    }

    /// The report of `rater`.
    pub fn report_file(&self, rater: &str) -> PathBuf {
        self.run.human_report(&self.split, &self.mode, rater)
    }

    /// The episodes `rater` finished, in the order they ended.
    pub fn finished(&self, rater: &str) -> Result<Vec<HumanEpisode>, HumanLogError> {
        Ok(read_json_lines(&self.results_file(rater))?)
    }

    /// The report of `rater`'s finished `episodes` (what [`HumanLog::append`] writes).
    pub fn report(&self, rater: &str, episodes: &[HumanEpisode]) -> EvalReport {
        let results: Vec<EpisodeResult> = episodes.iter().map(|e| e.result.clone()).collect();
        let mut report = EvalReport::new(HUMAN_POLICY, &self.split, &self.mode, &results);
        report.rater = Some(rater.to_string());
        report
    }

    /// Appends `episode` to its rater's results (synced to disk), then rewrites the rater's
    /// report from every episode they finished; returns the report and its path.
    pub fn append(&self, episode: &HumanEpisode) -> Result<(EvalReport, PathBuf), HumanLogError> {
        let _guard = self.lock.lock().unwrap_or_else(|p| p.into_inner());
        let path = self.results_file(&episode.rater);
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| HumanLogError::Io { path, source }
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        let mut line = serde_json::to_string(episode).map_err(|source| HumanLogError::Encode {
            path: path.clone(),
            source,
        })?;
        line.push('\n');
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        // Another viewer on the same run appends to the same file.
        file.lock().map_err(io(&path))?;
        cut_torn_tail(&mut file, &path).map_err(io(&path))?;
        file.write_all(line.as_bytes()).map_err(io(&path))?;
        file.sync_data().map_err(io(&path))?;
        let episodes: Vec<HumanEpisode> = read_json_lines(&path)?;
        drop(file);
        let report = self.report(&episode.rater, &episodes);
        let report_path = self.report_file(&episode.rater);
        write_whole(&report_path, &report)?;
        Ok((report, report_path))
    }
}

/// Cuts `file` after its last newline when its last line has none (a crash in the middle of
/// an append), so the next line starts on a line of its own.
fn cut_torn_tail(file: &mut File, path: &Path) -> std::io::Result<()> {
    let len = file.metadata()?.len();
    if len == 0 {
        return Ok(());
    }
    let mut last = [0u8];
    file.seek(SeekFrom::Start(len - 1))?;
    file.read_exact(&mut last)?;
    if last[0] == b'\n' {
        return Ok(());
    }
    let mut text = Vec::with_capacity(len as usize);
    file.seek(SeekFrom::Start(0))?;
    file.read_to_end(&mut text)?;
    let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    tracing::warn!(
        "{}: its last line was cut short ({} bytes); dropped before the next append",
        path.display(),
        text.len() - keep
    );
    file.set_len(keep as u64)?;
    file.sync_data()
}

/// Writes `value` as pretty JSON to `path` through a temporary file renamed over it, so a
/// reader sees the old report or the new one, never a part.
fn write_whole<T: Serialize>(path: &Path, value: &T) -> Result<(), HumanLogError> {
    let io = |source| HumanLogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = serde_json::to_string_pretty(value).map_err(|source| HumanLogError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    let partial = path.with_extension("json.partial");
    let mut file = File::create(&partial).map_err(io)?;
    file.write_all(text.as_bytes()).map_err(io)?;
    file.sync_data().map_err(io)?;
    drop(file);
    std::fs::rename(&partial, path).map_err(io)
}
