//! The sacnav supervisor: one program, `sacnav`, that runs a whole run on this machine.
//!
//! `sacnav launch` starts the replay, the learner and N collectors (or, on a collector
//! machine, the collectors and the bridge's export), restarts any that dies under the
//! [`RestartPolicy`] (a process dying within 5 s of its start 5 times in a row stops the run),
//! prints a status line every second from the typed statuses the processes write
//! ([`RunStatus`]), and stops everything in [`shutdown_order`]: collectors, learner, bridge,
//! replay. `sacnav train` runs such a launch with the learner, evaluates the newest intact
//! checkpoint on held-out episodes while it trains ([`EvalSchedule`]), then makes the final
//! table and the report. `sacnav soak` runs the learning loop while it SIGKILLs collectors,
//! the replay and the learner on a [`KillSchedule`], then checks the store, the learner's
//! resumes and every long-lived process's memory ([`MemoryWatch`]) and writes a
//! [`SoakReport`]. `sacnav study` trains every arm of a [`StudyFile`] with every seed to a
//! budget in updates or environment steps, evaluates each run and the baselines on the same
//! episodes and writes a [`StudyTable`] with bootstrap intervals; stopped or killed, it goes
//! on where it stopped ([`Study`]). `scripts/launch.sh`, `scripts/train.sh` and `scripts/soak.sh` are their
//! entry points.
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use clap::Parser;
//! use sacnav_supervisor::{LaunchArgs, LaunchPlan, Launcher, Outcome};
//!
//! #[derive(Parser)]
//! struct Cli {
//!     #[command(flatten)]
//!     launch: LaunchArgs,
//! }
//!
//! let cli = Cli::parse_from(["launch", "--collectors", "2", "--seconds", "10"]);
//! let plan = LaunchPlan::new(&cli.launch).unwrap();
//! let stop = AtomicBool::new(false);
//! let outcome = Launcher::new(plan).unwrap().run(&stop).unwrap();
//! assert_eq!(outcome, Outcome::Succeeded);
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod bootstrap;
mod eval_schedule;
mod exit;
mod interrupts;
mod json_tail;
mod kill_schedule;
mod launch_args;
mod launch_plan;
mod launcher;
mod learner_budget;
mod leftovers;
mod log_excerpt;
mod logging;
mod memory_watch;
mod process_memory;
mod process_role;
mod report_step;
mod restart_counts;
mod restart_policy;
mod run_result;
mod soak;
mod soak_args;
mod soak_plan;
mod soak_report;
mod status_line;
mod study;
mod study_args;
mod study_det_table;
mod study_event;
mod study_figures;
mod study_file;
mod study_layout;
mod study_people_table;
mod study_plan;
mod study_table;
#[cfg(test)]
mod study_test_report;
mod supervised;
mod train_args;
mod trained_run;
mod trainer;

pub use bootstrap::{
    DIFFERENCE_METHOD, INTERVAL_METHOD, Interval, RESAMPLES, bootstrap, bootstrap_difference,
};
pub use eval_schedule::{EvalSchedule, SAMPLE_EVERY};
pub use exit::Exit;
pub use interrupts::Interrupts;
pub use json_tail::{last_line, last_record, read_record};
pub use kill_schedule::{KillSchedule, Victim};
pub use launch_args::{LAUNCH_HELP, LaunchArgs, PolicyArg, Source};
pub use launch_plan::{LaunchPlan, LaunchPlanError, Side};
pub use launcher::{LaunchError, Launcher, Outcome};
pub use learner_budget::LearnerBudget;
pub use leftovers::kill_leftovers;
pub use log_excerpt::{crash_excerpt, is_error_line, last_lines, read_log_tail};
pub use logging::{LogFormat, init_logging};
pub use memory_watch::{JUDGED_SPAN_S, JudgedProcess, MemoryWatch};
pub use process_memory::ProcessMemory;
pub use process_role::{ProcessRole, shutdown_order};
pub use report_step::{ReportStep, StepEnd};
pub use restart_counts::RestartCounts;
pub use restart_policy::{RestartPolicy, Verdict};
pub use run_result::{RunResult, ScoreSummary};
pub use soak::{Soak, SoakError};
pub use soak_args::{SOAK_HELP, SoakArgs};
pub use soak_plan::{SoakPlan, SoakPlanError, WATCHED};
pub use soak_report::{Kills, MemoryAtBothEnds, SoakReport, learner_resumed_and_grew};
pub use status_line::RunStatus;
pub use study::{RunEnd, STUDY_BASELINES, Study, StudyError, StudyOptions, StudyOutcome};
pub use study_args::{STUDY_HELP, StudyArgs};
pub use study_det_table::{DetArm, DetRow, DetTable, EVERY_CLASS};
pub use study_event::StudyEvent;
pub use study_file::{
    PaperArm, PaperScore, StudyArm, StudyEval, StudyFile, StudyFileError, StudySplit,
};
pub use study_layout::StudyLayout;
pub use study_people_table::{HUMAN, PeopleRow, PeopleTable, Scored};
pub use study_plan::{PlannedRun, StudyPlan, StudyPlanError};
pub use study_table::{ArmRow, BaselineRow, BestArmDifference, GroupRow, StudyTable};
pub use supervised::{Death, Spawn, SpawnError, Stdout, Supervised};
pub use train_args::{TRAIN_HELP, TrainArgs};
pub use trained_run::TrainedRun;
pub use trainer::{TrainError, TrainOutcome, TrainPlan, TrainPlanError, Trainer};
