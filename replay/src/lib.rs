//! The sacnav replay process: discovers every collector of a run over iceoryx2, validates its
//! frames, groups them into unrolls and commits them into the [`sacnav_store`] shards, and
//! reports its status for the launcher.
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use sacnav_replay::Ingest;
//! use sacnav_shared::{Config, RunIpc};
//! use sacnav_store::ShardStore;
//!
//! let dir = std::path::Path::new("runs/demo");
//! let config = Config::load(None).unwrap();
//! let (store, recovery) = ShardStore::open(dir, &config).unwrap();
//! let run = RunIpc::for_dir(dir).unwrap();
//! let mut ingest = Ingest::new(run, config, store, recovery).unwrap();
//! let stop = AtomicBool::new(false);
//! ingest.run(&stop, |_status| {}).unwrap();
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod dead_node_sweep;
mod ingest;
mod ingest_sink;
mod replay_status;
mod run_clean;

pub use dead_node_sweep::sweep_dead_nodes;
pub use ingest::{Ingest, IngestError};
pub use replay_status::{IngestCounters, ReplayStatus};
pub use run_clean::{CleanError, clean_run_dir};
