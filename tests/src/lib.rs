//! Helpers for sacnav's process-level tests and the benchmark ([`bench`]): locating the built
//! binaries, supervising child processes, reading their CPU and memory use and the replay's
//! status file.
//!
//! ```no_run
//! use sacnav_tests::{Proc, bin, wait_for_status};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let replay = Proc::spawn("replay", std::process::Command::new(bin("sacnav-replay"))
//!     .args(["run", "--dir"]).arg(dir.path())).unwrap();
//! let status = wait_for_status(dir.path(), std::time::Duration::from_secs(10), |_| true).unwrap();
//! assert_eq!(status["state"], "running");
//! drop(replay); // SIGKILL and reap
//! ```

pub mod bench;
mod net;
mod proc_usage;
mod procs;
mod shm_snapshot;
mod status;

pub use net::{free_tcp_port, read_json};
pub use proc_usage::ProcUsage;
pub use procs::{Proc, bin};
pub use shm_snapshot::{
    SHM_DIR, ShmSnapshot, held_by, held_by_in, iceoryx2_root, owner_of, owners_of_dirs,
};
pub use status::{read_status, wait_for_status};
