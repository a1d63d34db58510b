//! The line the supervisor prints every second, from the statuses the processes write.

use sacnav_bridge::ExportStatus;
use sacnav_eval::HeldOutPoint;
use sacnav_learner::TrainMetrics;
use sacnav_replay::ReplayStatus;
use sacnav_shared::RunDir;

use crate::json_tail::{last_record, read_record};

/// What the processes of a run last reported, read from its directory.
#[derive(Debug, Clone, Default)]
pub struct RunStatus {
    /// The replay's status file.
    pub replay: Option<ReplayStatus>,
    /// The export's status file (a collector machine).
    pub export: Option<ExportStatus>,
    /// The learner's newest metrics line.
    pub learner: Option<TrainMetrics>,
    /// The newest held-out evaluation.
    pub held_out: Option<HeldOutPoint>,
}

impl RunStatus {
    /// Reads what `run` holds now: the replay's or the export's status and, when `learner`,
    /// the learner's newest metrics line and held-out evaluation.
    pub fn read(run: &RunDir, collector_machine: bool, learner: bool) -> Self {
        Self {
            replay: (!collector_machine)
                .then(|| read_record(&run.status_json()))
                .flatten(),
            export: collector_machine
                .then(|| read_record(&run.bridge_export_json()))
                .flatten(),
            learner: learner.then(|| last_record(&run.metrics_file())).flatten(),
            held_out: learner.then(|| last_record(&run.heldout_file())).flatten(),
        }
    }

    /// The pipeline's part: the replay's line, or on a collector machine the export's.
    pub fn pipeline_line(&self, collector_machine: bool) -> String {
        if collector_machine {
            self.export
                .as_ref()
                .map_or_else(|| "export: starting".to_string(), ExportStatus::line)
        } else {
            self.replay
                .as_ref()
                .map_or_else(|| "no status yet".to_string(), ReplayStatus::line)
        }
    }

    /// The learner's part: updates, rate and waiting share, then the newest held-out score.
    pub fn learner_line(&self) -> String {
        let mut line = match &self.learner {
            Some(m) => format!(
                "learner: {} updates, {:.2}/s, waiting {:.0} %",
                m.updates,
                m.updates_per_s,
                100.0 * m.wait_fraction
            ),
            None => "learner: waiting".to_string(),
        };
        if let Some(h) = &self.held_out {
            line.push_str(&format!(
                " | held-out SR {:.2} SPL {:.2} (update {})",
                h.sr, h.spl, h.updates
            ));
        }
        line
    }

    /// The whole line after `seconds` of running with `restarts` restarts so far.
    pub fn line(
        &self,
        seconds: u64,
        collector_machine: bool,
        learner: bool,
        restarts: u64,
    ) -> String {
        let learner_part = if learner {
            format!(" | {}", self.learner_line())
        } else {
            String::new()
        };
        format!(
            "[{seconds:4}s] {}{learner_part} | restarts {restarts}",
            self.pipeline_line(collector_machine)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(updates: u64) -> TrainMetrics {
        TrainMetrics {
            updates,
            seconds: 10.0,
            critic_loss: 0.1,
            actor_loss: 0.2,
            alpha_loss: 0.0,
            alpha: 0.003,
            entropy: -1.0,
            q_mean: 0.5,
            updates_per_s: 4.256,
            sampled_steps_per_s: 1.0,
            inserted_steps_per_s: 1.0,
            wait_fraction: 0.125,
            sampled_steps: 1,
            inserted_steps: 1,
            sample_ratio: 2.0,
        }
    }

    #[test]
    fn the_line_is_read_from_the_files_the_processes_write() {
        let dir = tempfile::tempdir().expect("tempdir");
        let run = RunDir::new(dir.path());
        let empty = RunStatus::read(&run, false, true);
        assert_eq!(
            empty.line(3, false, true, 0),
            "[   3s] no status yet | learner: waiting | restarts 0"
        );
        std::fs::create_dir_all(run.learner()).expect("learner dir");
        let lines: String = [metrics(10), metrics(20)]
            .iter()
            .map(|m| serde_json::to_string(m).expect("json") + "\n")
            .collect();
        std::fs::write(run.metrics_file(), lines).expect("metrics");
        let status = RunStatus::read(&run, false, true);
        assert_eq!(
            status.learner_line(),
            "learner: 20 updates, 4.26/s, waiting 12 %"
        );
        // Without a learner its files are not read.
        assert!(RunStatus::read(&run, false, false).learner.is_none());
    }

    #[test]
    fn a_collector_machine_shows_its_export() {
        let dir = tempfile::tempdir().expect("tempdir");
        let run = RunDir::new(dir.path());
        assert_eq!(
            RunStatus::read(&run, true, false).pipeline_line(true),
            "export: starting"
        );
        let export = ExportStatus {
            state: "running".into(),
            frames: 1200,
            frames_per_s: 300.4,
            connected: true,
            weights_version: Some(4),
            ..ExportStatus::default()
        };
        sacnav_bridge::write_status(&run.bridge_export_json(), &export);
        let status = RunStatus::read(&run, true, false);
        assert_eq!(status.export.as_ref(), Some(&export));
        assert_eq!(
            status.line(12, true, false, 1),
            "[  12s] export running: 1200 frames, 300 frames/s, import connected true, weights 4 | restarts 1"
        );
    }
}
