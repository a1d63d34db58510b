//! Process-level tests of the pipeline, one binary: real replay, collector, launcher and
//! learner processes in a temp dir each, killed with SIGKILL at random moments.

mod bench_runs;
mod bridge;
mod checking_sampler;
mod configs;
mod hostile;
mod launcher;
mod learner;
mod learner_run;
mod learning;
mod permissions;
mod resend;
mod run;
mod sample_ratio;
mod shm;
mod sigkill;
mod sim;
mod soak;
mod study;
mod tensorboard;
mod train;
