//! How long a run took to reach a held-out success rate: the wall time, environment steps and
//! learner updates of its first held-out evaluation at or above each threshold.

use serde::{Deserialize, Serialize};

use crate::held_out::HeldOutPoint;

/// The held-out success rates a report times.
pub const SR_THRESHOLDS: [f64; 3] = [0.3, 0.5, 0.6];

/// When a run's held-out success rate first reached `sr`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeToSr {
    /// The threshold.
    pub sr: f64,
    /// The first held-out evaluation at or above it; `None` if none was.
    pub reached: Option<SrReached>,
}

/// The held-out evaluation that first reached a threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SrReached {
    /// Minutes from the start of the run to the start of that evaluation.
    pub minutes: f64,
    /// Environment steps the replay had stored then.
    pub frames: u64,
    /// The checkpoint's learner updates.
    pub updates: u64,
    /// The success rate it measured.
    pub measured_sr: f64,
}

impl TimeToSr {
    /// For each of [`SR_THRESHOLDS`], the earliest of `points` (in time) at or above it; wall
    /// time is counted from `run_start_unix_s`.
    pub fn of_run(points: &[HeldOutPoint], run_start_unix_s: f64) -> Vec<Self> {
        let mut by_time: Vec<&HeldOutPoint> = points.iter().collect();
        by_time.sort_by(|a, b| a.unix_s.total_cmp(&b.unix_s));
        SR_THRESHOLDS
            .iter()
            .map(|&sr| Self {
                sr,
                reached: by_time.iter().find(|p| p.sr >= sr).map(|p| SrReached {
                    minutes: (p.unix_s - run_start_unix_s) / 60.0,
                    frames: p.frames,
                    updates: p.updates,
                    measured_sr: p.sr,
                }),
            })
            .collect()
    }

    /// A Markdown table of `times`, one row per threshold.
    pub fn markdown(times: &[Self]) -> String {
        let mut t = String::from(
            "| held-out SR | minutes | environment steps | learner updates | measured SR |\n|---|---|---|---|---|\n",
        );
        for x in times {
            match &x.reached {
                Some(r) => t.push_str(&format!(
                    "| ≥ {:.1} | {:.1} | {} | {} | {:.3} |\n",
                    x.sr, r.minutes, r.frames, r.updates, r.measured_sr
                )),
                None => t.push_str(&format!("| ≥ {:.1} | not reached | | | |\n", x.sr)),
            }
        }
        t
    }
}
