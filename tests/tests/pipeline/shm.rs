//! Shared-memory shards of a deleted run directory are found and removed.

use std::process::Command;
use std::time::Duration;

use sacnav_shared::{RunDir, RunIpc};
use sacnav_tests::{bin, wait_for_status};

use crate::run::Run;

#[test]
fn shm_shards_of_a_deleted_run_directory_are_found_and_removed() {
    let run = Run::new();
    let mut replay = run.replay();
    wait_for_status(run.path(), Duration::from_secs(20), |_| true).expect("replay status");
    replay.stop(Duration::from_secs(10)).expect("replay stops");
    let target = std::fs::read_link(RunDir::new(run.path()).shards()).expect("shards symlink");
    assert!(target.starts_with("/dev/shm") && target.join("index.snv").is_file());
    // The run directory disappears without `clean`: its shards are orphans now.
    let ipc = RunIpc::for_dir(run.path()).expect("run ipc");
    std::fs::remove_dir_all(run.path()).expect("remove run dir");
    let out = Command::new(bin("sacnav-replay"))
        .args(["clean", "--orphans"])
        .output()
        .expect("clean --orphans");
    assert!(out.status.success());
    assert!(
        !target.exists(),
        "orphaned shards survived: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        ipc.leftover_files().is_empty(),
        "{:?}",
        ipc.leftover_files()
    );
}
