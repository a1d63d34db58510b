//! `report/final.json`: the final table's reports and how long the run took to reach each
//! held-out success rate.

use serde::{Deserialize, Serialize};

use crate::final_evaluation::final_markdown;
use crate::metrics::EvalReport;
use crate::time_to_sr::TimeToSr;

/// What the final evaluation of a training run leaves in `report/final.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinalReport {
    /// One report per policy, as `sacnav-eval --json` writes it, the learned policy first.
    pub reports: Vec<EvalReport>,
    /// When the held-out success rate first reached 0.3, 0.5 and 0.6 while training.
    pub time_to_sr: Vec<TimeToSr>,
}

impl FinalReport {
    /// `report/final.md`: the final table ([`final_markdown`]), then the time to each held-out
    /// success rate.
    pub fn markdown(&self) -> String {
        format!(
            "{}\nTime to a held-out success rate (the first held-out evaluation at or above it):\n\n{}",
            final_markdown(&self.reports),
            TimeToSr::markdown(&self.time_to_sr)
        )
    }
}
