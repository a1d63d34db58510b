//! The lines of a study's log: what it started and finished, one JSON object a line.

use serde::{Deserialize, Serialize};

/// One line of a study's `log.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyEvent {
    /// Seconds since the Unix epoch.
    pub unix_s: f64,
    /// The run it is about (empty for the study as a whole).
    pub run: String,
    /// What happened: `train` (a training started), `trained`, `evaluated`, `done`,
    /// `failed`, `stopped`, `baselines`, `tables`.
    pub event: String,
    /// More about it, where there is more.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub detail: String,
}
