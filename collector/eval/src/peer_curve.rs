//! One learner's held-out curve, read for the figure that sets learners side by side
//! (`sacnav-report peers`): sacnav's own training runs and the learning peers trained on its
//! env, each checkpoint scored on the same held-out episodes.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::json_lines::{JsonLinesError, read_json_lines};

/// One scored checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Training minutes when it was taken.
    pub minutes: f64,
    /// Environment steps the learner had collected by then.
    pub env_steps: u64,
    /// Held-out success rate.
    pub sr: f64,
    /// Held-out SPL.
    pub spl: f64,
}

/// A learner's curve: its name in the figure and its points in order.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerCurve {
    /// Its name in the legend.
    pub label: String,
    /// The points, in the order of the file.
    pub points: Vec<CurvePoint>,
}

/// Why a curve could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PeerCurveError {
    /// A `LABEL=FILE` argument without its `=` or either side.
    #[error("'{0}' is not LABEL=FILE")]
    Spec(String),
    /// The file could not be read, or a line is neither form.
    #[error(transparent)]
    Read(#[from] JsonLinesError),
    /// No point, or a training run's file with a single one (its start cannot be told).
    #[error("{path}: {why}")]
    TooFew {
        /// The file.
        path: PathBuf,
        /// What is missing.
        why: &'static str,
    },
}

/// A line in either form the figure reads.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Line {
    /// A peer's `results.jsonl` (tests/peer/): training minutes and environment steps (the
    /// replay's `inserted_frames` for python/examples/torch_sac.py, one frame a step).
    Peer {
        minutes: f64,
        #[serde(alias = "inserted_frames")]
        env_steps: u64,
        sr: f64,
        spl: f64,
    },
    /// A training run's `report/heldout.jsonl`: the evaluation's start and the replay's frames.
    Report {
        unix_s: f64,
        frames: u64,
        sr: f64,
        spl: f64,
    },
}

impl PeerCurve {
    /// Reads `LABEL=FILE`.
    ///
    /// # Errors
    /// [`PeerCurveError`] naming the argument or the file.
    pub fn from_spec(spec: &str) -> Result<Self, PeerCurveError> {
        match spec.split_once('=') {
            Some((label, path)) if !label.is_empty() && !path.is_empty() => {
                Self::read(label, Path::new(path))
            }
            _ => Err(PeerCurveError::Spec(spec.to_string())),
        }
    }

    /// Reads the curve at `path`: a peer's `results.jsonl` (each line with `minutes`,
    /// `env_steps`, `sr`, `spl`) or a training run's `report/heldout.jsonl`, whose minutes
    /// count from one evaluation interval (the time between its first two evaluations)
    /// before the first, as the training schedule places them.
    ///
    /// # Errors
    /// [`PeerCurveError`] naming the file.
    pub fn read(label: &str, path: &Path) -> Result<Self, PeerCurveError> {
        let lines: Vec<Line> = read_json_lines(path)?;
        let too_few = |why| PeerCurveError::TooFew {
            path: path.to_path_buf(),
            why,
        };
        let starts: Vec<f64> = lines
            .iter()
            .filter_map(|l| match l {
                Line::Report { unix_s, .. } => Some(*unix_s),
                Line::Peer { .. } => None,
            })
            .collect();
        let t0 = match starts.as_slice() {
            [] => 0.0,
            [first, second, ..] => first - (second - first),
            [_] => return Err(too_few("a training run's file needs two evaluations")),
        };
        let points: Vec<CurvePoint> = lines
            .into_iter()
            .map(|l| match l {
                Line::Peer {
                    minutes,
                    env_steps,
                    sr,
                    spl,
                } => CurvePoint {
                    minutes,
                    env_steps,
                    sr,
                    spl,
                },
                Line::Report {
                    unix_s,
                    frames,
                    sr,
                    spl,
                } => CurvePoint {
                    minutes: (unix_s - t0) / 60.0,
                    env_steps: frames,
                    sr,
                    spl,
                },
            })
            .collect();
        if points.is_empty() {
            return Err(too_few("no scored checkpoint"));
        }
        Ok(Self {
            label: label.to_string(),
            points,
        })
    }
}
