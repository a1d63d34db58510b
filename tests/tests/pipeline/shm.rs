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

#[test]
fn a_snapshot_counts_only_what_runs_started_after_it_left() {
    use sacnav_tests::{ShmSnapshot, held_by_in, owner_of};
    assert_eq!(
        owner_of("snv0ce975c78f12_9204dd_node.0_10_0.global_mgmt").as_deref(),
        Some("snv0ce975c78f12_")
    );
    assert_eq!(
        owner_of("sacnav-shards-e8f30ce975c78f12").as_deref(),
        Some("sacnav-shards-e8f30ce975c78f12")
    );
    for other in [
        "snvXYZ",
        "snv0ce975c78f1_x",
        "snv0ce975c78f12x",
        "iox2_abc",
        "sem.x",
    ] {
        assert_eq!(owner_of(other), None, "{other}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let shm = tmp.path().join("shm");
    let root = tmp.path().join("iceoryx2");
    let nodes = root.join("nodes");
    std::fs::create_dir_all(&shm).unwrap();
    std::fs::create_dir_all(nodes.join("111")).unwrap();
    let touch = |p: std::path::PathBuf| std::fs::write(p, b"x").unwrap();
    // A run that was there before (a training beside the tests) and someone else's file.
    touch(shm.join("snv0000000000aa_1.data"));
    touch(shm.join("someone-elses"));
    touch(nodes.join("111").join("snv0000000000aa_node.details"));
    let before = ShmSnapshot::take_in(&shm, &root);
    assert!(before.left_in(&shm, &root).is_empty());
    // The old run adds files, a new run leaves a counter, a shard directory and a node
    // directory with its files; iceoryx2 empties another node directory and leaves it.
    touch(shm.join("snv0000000000aa_2.data"));
    touch(shm.join("snv0000000000bb_node.0_10_0.global_mgmt"));
    std::fs::create_dir_all(shm.join("sacnav-shards-00000000000000bb")).unwrap();
    std::fs::create_dir_all(nodes.join("222")).unwrap();
    touch(nodes.join("222").join("snv0000000000bb_node.details"));
    std::fs::create_dir_all(nodes.join("333")).unwrap();
    touch(shm.join("more-of-someone-else"));
    let left = before.left_in(&shm, &root);
    assert_eq!(
        left,
        vec![
            nodes.join("222").join("snv0000000000bb_node.details"),
            nodes.join("333"),
            shm.join("sacnav-shards-00000000000000bb"),
            shm.join("snv0000000000bb_node.0_10_0.global_mgmt"),
        ]
    );
    // Asked by its owners alone, the new run's files are found, the old run's and another
    // new owner's (the shard directory) are not.
    let owners = std::collections::BTreeSet::from(["snv0000000000bb_".to_string()]);
    assert_eq!(
        held_by_in(&owners, &shm, &root),
        vec![
            nodes.join("222").join("snv0000000000bb_node.details"),
            shm.join("snv0000000000bb_node.0_10_0.global_mgmt"),
        ]
    );
}

#[test]
fn the_ingest_benchmark_leaves_nothing_in_shared_memory() {
    let out = Command::new(bin("sacnav-bench"))
        .args(["ingest", "--runs", "1", "--frames", "20000"])
        .output()
        .expect("sacnav-bench ingest");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("left nothing in /dev/shm"),
        "the benchmark did not say so: {stderr}"
    );
    // The table, then the JSON (pretty: only its own braces start a line).
    let stdout = String::from_utf8_lossy(&out.stdout);
    let start = stdout.find("\n{\n").map_or(0, |i| i + 1);
    let json: serde_json::Value = serde_json::from_str(&stdout[start..]).expect("its JSON");
    assert_eq!(json["shm_left"], serde_json::json!([]));
}
