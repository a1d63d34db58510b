//! Permissions: what a run creates is its user's alone (files 0600, folders 0700), and another
//! user can neither read the store nor publish into the run's services.

use std::ffi::OsStr;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use sacnav_shared::{RunDir, RunIpc};
use sacnav_tests::{Proc, bin, read_status, wait_for_status};

use crate::run::CONFIG;

/// The uid and gid the other user runs as (`nobody` and `nogroup` on Debian).
const OTHER_USER: u32 = 65534;

/// `root` and every file and folder under it, symlinks neither listed nor followed, with
/// their permission bits and whether each is a folder.
fn modes_under(root: &Path) -> Vec<(PathBuf, u32, bool)> {
    let mut found = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let meta = std::fs::symlink_metadata(&dir).expect("metadata");
        found.push((dir.clone(), meta.permissions().mode() & 0o777, true));
        for entry in std::fs::read_dir(&dir).expect("read dir") {
            let path = entry.expect("dir entry").path();
            let meta = std::fs::symlink_metadata(&path).expect("metadata");
            if meta.is_dir() {
                dirs.push(path);
            } else if meta.is_file() {
                found.push((path, meta.permissions().mode() & 0o777, false));
            }
        }
    }
    found
}

/// Asserts that the run directory `run_dir`, its `/dev/shm` shards (when `shards` is a
/// symlink) and the run's iceoryx2 files are its owner's alone: folders 0700, files 0600.
pub fn assert_owner_only(run_dir: &Path) {
    let mut entries = modes_under(run_dir);
    let shards = RunDir::new(run_dir).shards();
    if shards.is_symlink() {
        entries.extend(modes_under(
            &std::fs::read_link(&shards).expect("shards link"),
        ));
    }
    let open: Vec<String> = entries
        .iter()
        .filter(|(_, mode, dir)| *mode != if *dir { 0o700 } else { 0o600 })
        .map(|(p, mode, _)| format!("{} {mode:o}", p.display()))
        .collect();
    assert!(open.is_empty(), "not owner-only: {open:?}");
    let ipc = RunIpc::for_dir(run_dir).expect("run ipc");
    let open_ipc: Vec<_> = ipc
        .leftover_files()
        .into_iter()
        .filter_map(|p| {
            let meta = std::fs::symlink_metadata(&p).ok()?;
            let mode = meta.permissions().mode() & 0o777;
            (!meta.is_dir() && mode & 0o077 != 0).then(|| format!("{} {mode:o}", p.display()))
        })
        .collect();
    assert!(
        open_ipc.is_empty(),
        "iceoryx2 files others may open: {open_ipc:?}"
    );
}

/// Runs `program args` as the other user (for at most a minute), or `None` where this test
/// cannot switch users (not root, or no `setpriv`).
fn as_other_user(program: &Path, args: &[&OsStr]) -> Option<Output> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return None;
    }
    let id = OTHER_USER.to_string();
    Command::new("setpriv")
        .args([
            &format!("--reuid={id}"),
            &format!("--regid={id}"),
            "--clear-groups",
            "--",
        ])
        .args(["timeout", "60"])
        .arg(program)
        .args(args)
        .output()
        .ok()
}

#[test]
fn another_user_can_neither_read_the_store_nor_publish_into_the_run() {
    let tmp = tempfile::tempdir().expect("temp dir");
    // Anyone may enter the temp dir and run the copied tool: only the run's own modes guard it.
    std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let config = tmp.path().join("config.toml");
    std::fs::write(&config, CONFIG).expect("config");
    std::fs::set_permissions(&config, std::fs::Permissions::from_mode(0o644)).expect("chmod");
    let hostile = tmp.path().join("sacnav-hostile");
    std::fs::copy(bin("sacnav-hostile"), &hostile).expect("copy the hostile publisher");
    std::fs::set_permissions(&hostile, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let run_dir = tmp.path().join("run");
    let spawn = |name: &str, args: &[&str]| {
        let mut cmd = Command::new(bin(name));
        cmd.args(args)
            .arg("--dir")
            .arg(&run_dir)
            .arg("--config")
            .arg(&config);
        Proc::spawn(name, &mut cmd).expect("spawn")
    };
    let mut replay = spawn("sacnav-replay", &["run"]);
    wait_for_status(&run_dir, Duration::from_secs(20), |_| true).expect("replay status");
    let mut collector = spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--id", "0", "--frames", "300"],
    );
    let (status, out) = collector
        .wait_timeout(Duration::from_secs(60))
        .expect("collector finishes");
    assert!(status.success(), "{out}");
    wait_for_status(&run_dir, Duration::from_secs(20), |s| {
        s["frames"].as_u64() >= Some(300)
    })
    .expect("frames stored");
    assert_owner_only(&run_dir);

    let shm_shards = std::fs::read_link(RunDir::new(&run_dir).shards()).expect("shards link");
    let index = std::fs::read_dir(&shm_shards)
        .expect("shards")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_none_or(|e| e != "lock"))
        .expect("a store file");
    let Some(out) = as_other_user(Path::new("cat"), &[index.as_os_str()]) else {
        eprintln!("not root: the other-user half of this test needs root and setpriv");
        return;
    };
    assert!(
        !out.status.success(),
        "the other user read {}",
        index.display()
    );
    let version = as_other_user(&hostile, &[OsStr::new("--version")]).expect("setpriv");
    assert!(
        version.status.success(),
        "the other user cannot run the copied tool at all: {version:?}"
    );
    for target in [&shm_shards, &run_dir] {
        let out = as_other_user(Path::new("ls"), &[target.as_os_str()]).expect("setpriv");
        assert!(
            !out.status.success(),
            "the other user listed {}",
            target.display()
        );
    }
    let status_json = RunDir::new(&run_dir).status_json();
    let out = as_other_user(Path::new("cat"), &[status_json.as_os_str()]).expect("setpriv");
    assert!(!out.status.success(), "the other user read the status");
    for file in RunIpc::for_dir(&run_dir).expect("ipc").leftover_files() {
        if file.is_file() {
            let out = as_other_user(Path::new("cat"), &[file.as_os_str()]).expect("setpriv");
            assert!(
                !out.status.success(),
                "the other user read {}",
                file.display()
            );
        }
    }

    // Invalid frames published by the run's owner are counted; the other user's never arrive.
    let attack = |id: &'static str| {
        [
            OsStr::new("--dir"),
            run_dir.as_os_str(),
            OsStr::new("--config"),
            config.as_os_str(),
            OsStr::new("--id"),
            OsStr::new(id),
            OsStr::new("--count"),
            OsStr::new("7"),
        ]
    };
    let out = as_other_user(&hostile, &attack("7")).expect("setpriv");
    assert!(
        !out.status.success(),
        "the other user published into the run: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let own = Command::new(&hostile)
        .args(attack("8"))
        .output()
        .expect("hostile as the owner");
    assert!(own.status.success(), "{own:?}");
    let s = wait_for_status(&run_dir, Duration::from_secs(10), |s| {
        s["invalid"].as_u64() >= Some(7)
    })
    .expect("the owner's invalid frames are counted");
    std::thread::sleep(Duration::from_millis(300));
    let s = read_status(&run_dir).unwrap_or(s);
    assert_eq!(s["invalid"], 7, "{s}");
    let streams = s["streams"].as_array().expect("streams");
    assert!(
        streams.iter().all(|st| st[0] != 7),
        "a stream of the other user's: {s}"
    );

    let (status, _) = replay.stop(Duration::from_secs(20)).expect("replay stops");
    assert!(status.success());
    let clean = Command::new(bin("sacnav-replay"))
        .args(["clean", "--dir"])
        .arg(&run_dir)
        .status()
        .expect("clean");
    assert!(clean.success());
}
