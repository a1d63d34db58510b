//! What the training loop reports: one metrics line every `learner.metrics_every` updates and
//! a summary at the end.

use serde::{Deserialize, Serialize};

use crate::sac::SacStats;

/// One line of `learner/metrics.jsonl`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainMetrics {
    /// Updates so far (resumed ones included).
    pub updates: u64,
    /// Seconds since training started in this process.
    pub seconds: f64,
    /// Critic loss of the last update.
    pub critic_loss: f32,
    /// Actor loss of the last update.
    pub actor_loss: f32,
    /// Temperature loss of the last update.
    pub alpha_loss: f32,
    /// Entropy temperature α.
    pub alpha: f32,
    /// Policy entropy estimate.
    pub entropy: f32,
    /// Mean `Q₁` on the last batch.
    pub q_mean: f32,
    /// Updates per second since the previous line.
    pub updates_per_s: f64,
    /// Steps sampled per second since the previous line (burn-in included).
    pub sampled_steps_per_s: f64,
    /// Steps the replay committed per second since the previous line.
    pub inserted_steps_per_s: f64,
    /// Fraction of the time since the previous line spent waiting for batches or throttled
    /// by `learner.max_sample_ratio` or `learner.sample_ratio`.
    pub wait_fraction: f64,
    /// Steps sampled so far.
    pub sampled_steps: u64,
    /// Steps the store committed so far.
    pub inserted_steps: u64,
    /// The sample-to-insert ratio held so far: sampled steps per committed step beyond
    /// `learner.min_stored_steps` (0 before any).
    pub sample_ratio: f64,
}

impl TrainMetrics {
    /// Every field but the update count (the step they belong to) as a TensorBoard scalar
    /// tagged `learner/<field>`, sorted by tag.
    pub fn scalars(&self) -> Vec<(String, f64)> {
        let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(self) else {
            return Vec::new();
        };
        fields
            .into_iter()
            .filter(|(name, _)| name != "updates")
            .filter_map(|(name, v)| Some((format!("learner/{name}"), v.as_f64()?)))
            .collect()
    }

    /// The progress line printed to the terminal.
    pub fn progress_line(&self) -> String {
        format!(
            "{} updates | {:.2} updates/s | {:.0} sampled, {:.0} inserted steps/s | waiting {:.0} % | critic {:.3} | alpha {:.3} | entropy {:.2}",
            self.updates,
            self.updates_per_s,
            self.sampled_steps_per_s,
            self.inserted_steps_per_s,
            100.0 * self.wait_fraction,
            self.critic_loss,
            self.alpha,
            self.entropy
        )
    }
}

/// What a training run did, printed as JSON when it ends.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainSummary {
    /// Updates in total (resumed ones included).
    pub updates: u64,
    /// The checkpoint it resumed from.
    pub resumed_from: Option<String>,
    /// Steps sampled in total.
    pub sampled_steps: u64,
    /// Seconds this process ran.
    pub seconds: f64,
    /// The last update's statistics.
    pub last_update: SacStats,
}
