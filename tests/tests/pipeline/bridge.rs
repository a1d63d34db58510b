//! Collectors in another iceoryx2 domain (their own run directory, as on another machine)
//! feed the replay through `sacnav-bridge export` → zenoh over 127.0.0.1 → `sacnav-bridge
//! import`: their frames are stored beside local ones, nothing is lost while the bridge runs,
//! a SIGKILL of either bridge loses no committed unroll, ids stay unique, and remote learned
//! collectors act with the learner's weights.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use sacnav_shared::RunDir;
use sacnav_store::committed_unrolls;
use sacnav_tests::{Proc, bin, free_tcp_port, read_json};

use crate::learner_run::{
    LEARNED_COLLECTOR, LEARNER_CONFIG, LearnerRun, assert_acted_with_published_weights,
};
use crate::run::{assert_still_stored, committed_frames_of, verify_dir, wait_committed};

/// The remote side: a run directory of its own, its shared memory removed on drop.
struct Remote {
    dir: tempfile::TempDir,
}

impl Remote {
    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        sacnav_tests::bench::clean(self.path());
    }
}

struct Bridge<'a> {
    run: &'a LearnerRun,
    remote: &'a Remote,
    endpoint: String,
    name: String,
}

impl Bridge<'_> {
    fn import(&self) -> Command {
        let mut cmd = Command::new(bin("sacnav-bridge"));
        cmd.args(["import", "--dir"])
            .arg(&self.run.run_dir)
            .arg("--config")
            .arg(&self.run.config_path)
            .args(["--listen", &self.endpoint, "--run", &self.name])
            .arg("--plain-tcp");
        cmd
    }

    fn export(&self, ids: &str, name: &str) -> Command {
        let mut cmd = Command::new(bin("sacnav-bridge"));
        cmd.args(["export", "--dir"])
            .arg(self.remote.path())
            .arg("--config")
            .arg(&self.run.config_path)
            .args(["--connect", &self.endpoint, "--run", &self.name])
            .args(["--ids", ids, "--name", name])
            .arg("--plain-tcp");
        cmd
    }

    /// Starts the export of ids 100..104 and waits until the import admitted it.
    fn start_export(&self) -> Proc {
        let status = RunDir::new(self.remote.path()).bridge_export_json();
        let _ = std::fs::remove_file(&status);
        let mut export =
            Proc::spawn("export", &mut self.export("100..104", "remote-1")).expect("spawn export");
        let deadline = Instant::now() + Duration::from_secs(30);
        while read_json(&status).is_none_or(|s| s["state"] != "running") {
            assert!(export.is_running(), "the export exited");
            assert!(
                Instant::now() < deadline,
                "the import never admitted the export"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        export
    }

    fn remote_collector(&self, args: &[&str]) -> Proc {
        let mut cmd = Command::new(bin("sacnav-collector"));
        cmd.args(args)
            .arg("--dir")
            .arg(self.remote.path())
            .arg("--config")
            .arg(&self.run.config_path);
        Proc::spawn("remote collector", &mut cmd).expect("spawn remote collector")
    }
}

/// Makes a run's certificates in `dir` with `sacnav-bridge certs`: the import's naming
/// 127.0.0.1, and one pair for each of `exports`.
pub fn make_certs(dir: &Path, exports: &[&str]) {
    let mut cmd = Command::new(bin("sacnav-bridge"));
    cmd.args(["certs", "--out"])
        .arg(dir)
        .args(["--import-host", "127.0.0.1"]);
    for name in exports {
        cmd.args(["--export", name]);
    }
    let out = cmd.output().expect("sacnav-bridge certs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `base` with a [bridge] table naming the authority in `certs` and the pair `name`.
pub fn tls_config(base: &str, certs: &Path, name: &str) -> String {
    let file = |f: String| format!("{:?}", certs.join(f).display().to_string());
    format!(
        "{base}\n[bridge]\nca_certificate = {}\ncertificate = {}\nprivate_key = {}\n",
        file("ca.pem".into()),
        file(format!("{name}.pem")),
        file(format!("{name}-key.pem"))
    )
}

/// Runs `cmd` to its end (within `timeout`); its exit status and what it wrote to stderr.
fn run_to_end(cmd: &mut Command, timeout: Duration) -> (ExitStatus, String) {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let deadline = Instant::now() + timeout;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not end in {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    (status, err)
}

#[test]
fn remote_collectors_feed_the_replay_through_the_bridge_and_survive_its_sigkill() {
    let config = format!(
        "{}publish_every = 2\n",
        LEARNER_CONFIG.replace("capacity_mib = 64", "capacity_mib = 256")
    );
    let run = LearnerRun::start(&config);
    let remote = Remote {
        dir: tempfile::tempdir().expect("remote dir"),
    };
    let bridge = Bridge {
        run: &run,
        remote: &remote,
        endpoint: format!("tcp/127.0.0.1:{}", free_tcp_port().expect("port")),
        name: format!("test-{}", std::process::id()),
    };
    let a: PathBuf = run.run_dir.clone();
    let mut import = Proc::spawn("import", &mut bridge.import()).expect("spawn import");
    let mut export = bridge.start_export();
    let mut local = run.spawn(
        "sacnav-collector",
        &["--source", "synthetic", "--id", "0", "--rate", "400"],
    );

    // Nothing lost: every frame a remote collector hands over is stored, in order.
    let mut burst = bridge.remote_collector(&["--id", "100", "--frames", "1500"]);
    let (status, out) = burst
        .wait_timeout(Duration::from_secs(60))
        .expect("remote collector finishes");
    assert!(status.success(), "{out}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).expect("summary");
    assert_eq!(summary["frames"], 1500, "{summary}");
    // All of them are committed: once the collector has exited, the export tells the import,
    // and the replay ends its stream and commits the unroll it was writing, as it does for a
    // local collector.
    wait_committed(&a, 100, 1500, "the finished remote collector");
    assert_eq!(committed_frames_of(&a, 100), 1500);
    let s = sacnav_tests::read_status(&a).expect("replay status");
    assert_eq!(s["invalid"], 0, "{s}");

    // Ids stay unique: an export overlapping another's ids, or a collector's of the replay's
    // own host, is refused with a message that says why.
    let (status, err) = run_to_end(
        &mut bridge.export("102..110", "remote-2"),
        Duration::from_secs(30),
    );
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("overlap") && err.contains("remote-1"), "{err}");
    let (status, err) = run_to_end(
        &mut bridge.export("0..2", "remote-3"),
        Duration::from_secs(30),
    );
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("collector id 0"), "{err}");

    // The learning loop across the bridge: the learner on the replay's side, a steady
    // synthetic collector and two learned environments on the remote side.
    let mut learner = run.spawn("sacnav-learner", &["run"]);
    let mut steady = bridge.remote_collector(&["--id", "101", "--rate", "400"]);
    let mut learned = bridge.remote_collector(&[&LEARNED_COLLECTOR[..], &["--id", "102"]].concat());
    wait_committed(&a, 101, 300, "the steady remote collector");

    // SIGKILL of either bridge mid-run: every unroll committed before stays, unchanged, and
    // the same remote collector processes carry on once the bridge is back.
    for victim in ["export", "import"] {
        if victim == "export" {
            export.signal(libc::SIGKILL);
            export
                .wait_timeout(Duration::from_secs(5))
                .expect("killed export exits");
        } else {
            import.signal(libc::SIGKILL);
            import
                .wait_timeout(Duration::from_secs(5))
                .expect("killed import exits");
        }
        let snapshot = committed_unrolls(&a).expect("store");
        let from = committed_frames_of(&a, 101);
        std::thread::sleep(Duration::from_millis(500));
        if victim == "export" {
            export = bridge.start_export();
        } else {
            import = Proc::spawn("import", &mut bridge.import()).expect("respawn import");
        }
        wait_committed(
            &a,
            101,
            from + 300,
            &format!("after the {victim}'s SIGKILL"),
        );
        assert_still_stored(&a, &snapshot, &format!("before the {victim}'s SIGKILL"));
        assert!(steady.is_running() && learned.is_running() && local.is_running());
    }

    // Weights reach the remote side: the export passes them to its collectors.
    let deadline = Instant::now() + Duration::from_secs(60);
    let export_json = RunDir::new(remote.path()).bridge_export_json();
    while read_json(&export_json)
        .and_then(|s| s["weights_version"].as_u64())
        .is_none_or(|v| v < 4)
    {
        assert!(
            Instant::now() < deadline,
            "no weights reached the remote side"
        );
        assert!(learner.is_running(), "the learner exited");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_secs(2));
    let (status, learned_out) = learned
        .stop(Duration::from_secs(30))
        .expect("learned collector stops");
    assert!(status.success(), "{learned_out}");

    for p in [&mut steady, &mut local, &mut export, &mut import] {
        let (status, out) = p.stop(Duration::from_secs(20)).expect("stops on SIGTERM");
        assert!(status.success(), "{out}");
    }
    let import_json = read_json(&RunDir::new(&a).bridge_import_json()).expect("import status");
    assert_eq!(import_json["state"], "stopped", "{import_json}");
    assert_eq!(
        import_json["refused"],
        serde_json::json!({}),
        "{import_json}"
    );
    // The remote learned environments acted with weights the learner published (every
    // second update), passed on by the bridge.
    assert_acted_with_published_weights(&learned_out, &mut learner);

    // Remote and local frames side by side, every one intact.
    let (ok, report) = verify_dir(&a);
    assert!(ok, "verify failed: {report}");
    assert_eq!(report["bad_frames"], 0);
    let ids: std::collections::BTreeSet<u32> = committed_unrolls(&a)
        .expect("store")
        .iter()
        .map(|u| u.collector_id)
        .collect();
    for id in [0, 100, 101, 102, 103] {
        assert!(ids.contains(&id), "no unroll of collector {id}: {ids:?}");
    }
}

/// An export on a run directory of its own, with the config text `config`, carrying `ids`
/// as `name` to `endpoint` (`extra` after the usual arguments).
fn export_process(
    remote: &Path,
    config: &Path,
    endpoint: &str,
    run: &str,
    ids: &str,
    name: &str,
    extra: &[&str],
) -> Proc {
    let mut cmd = Command::new(bin("sacnav-bridge"));
    cmd.args(["export", "--dir"])
        .arg(remote)
        .arg("--config")
        .arg(config)
        .args([
            "--connect",
            endpoint,
            "--run",
            run,
            "--ids",
            ids,
            "--name",
            name,
        ])
        .args(extra);
    Proc::spawn("export", &mut cmd).expect("spawn export")
}

/// A synthetic collector in run directory `remote` with config `config`.
fn synthetic_collector(remote: &Path, config: &Path, id: u32) -> Proc {
    let mut cmd = Command::new(bin("sacnav-collector"));
    cmd.args([
        "--source",
        "synthetic",
        "--id",
        &id.to_string(),
        "--rate",
        "500",
    ])
    .arg("--dir")
    .arg(remote)
    .arg("--config")
    .arg(config);
    Proc::spawn("remote collector", &mut cmd).expect("spawn remote collector")
}

#[test]
fn an_export_without_a_certificate_of_the_runs_authority_is_refused_before_any_frame() {
    use crate::run::{CONFIG, Run};
    let ours = tempfile::tempdir().expect("certs");
    make_certs(ours.path(), &["collectors"]);
    // Another run's authority, with a pair of the very same names.
    let theirs = tempfile::tempdir().expect("other certs");
    make_certs(theirs.path(), &["collectors"]);

    let run = Run::with_config(&tls_config(CONFIG, ours.path(), "import"));
    let mut replay = run.replay();
    sacnav_tests::wait_for_status(run.path(), Duration::from_secs(20), |_| true)
        .expect("replay status");
    let port = free_tcp_port().expect("port");
    let endpoint = format!("tls/127.0.0.1:{port}");
    let name = format!("tls-{}", std::process::id());
    let mut import_cmd = Command::new(bin("sacnav-bridge"));
    import_cmd
        .args(["import", "--dir"])
        .arg(run.path())
        .arg("--config")
        .arg(&run.config_path)
        .args(["--listen", &endpoint, "--run", &name]);
    let mut import = Proc::spawn("import", &mut import_cmd).expect("spawn import");
    let import_status = RunDir::new(run.path()).bridge_import_json();
    let deadline = Instant::now() + Duration::from_secs(20);
    while read_json(&import_status).is_none() {
        assert!(import.is_running(), "the import exited");
        assert!(Instant::now() < deadline, "the import wrote no status");
        std::thread::sleep(Duration::from_millis(20));
    }

    // A collector machine whose certificate another authority signed, and one that speaks
    // plain TCP to the TLS port; each with a collector handing it frames.
    let stranger = Remote {
        dir: tempfile::tempdir().expect("remote dir"),
    };
    let stranger_config = stranger.path().join("stranger.toml");
    std::fs::write(
        &stranger_config,
        tls_config(CONFIG, theirs.path(), "collectors"),
    )
    .expect("write config");
    let plain = Remote {
        dir: tempfile::tempdir().expect("remote dir"),
    };
    let plain_config = plain.path().join("plain.toml");
    std::fs::write(&plain_config, CONFIG).expect("write config");
    let mut stranger_collector = synthetic_collector(stranger.path(), &stranger_config, 100);
    let mut plain_collector = synthetic_collector(plain.path(), &plain_config, 200);
    let mut stranger_export = export_process(
        stranger.path(),
        &stranger_config,
        &endpoint,
        &name,
        "100..104",
        "stranger",
        &[],
    );
    let plain_endpoint = format!("tcp/127.0.0.1:{port}");
    let mut plain_export = export_process(
        plain.path(),
        &plain_config,
        &plain_endpoint,
        &name,
        "200..204",
        "plain",
        &["--plain-tcp"],
    );
    std::thread::sleep(Duration::from_secs(8));
    assert!(stranger_export.is_running() && plain_export.is_running());
    // Neither got as far as a registration, let alone a frame.
    let status = read_json(&import_status).expect("import status");
    assert_eq!(status["frames"], 0, "{status}");
    assert_eq!(status["exports"], serde_json::json!([]), "{status}");
    assert_eq!(status["registrations_refused"], 0, "{status}");
    // Each export still waits for a session: no peer, nothing passed on.
    for remote in [&stranger, &plain] {
        let export = read_json(&RunDir::new(remote.path()).bridge_export_json())
            .expect("the export's status");
        assert_eq!(export["state"], "waiting", "{export}");
        assert_eq!(export["connected"], false, "{export}");
        assert_eq!(export["frames"], 0, "{export}");
    }
    let replay_status = sacnav_tests::read_status(run.path()).expect("replay status");
    assert_eq!(replay_status["frames"], 0, "{replay_status}");
    assert!(committed_unrolls(run.path()).expect("store").is_empty());

    // The same machine with a certificate of the run's own authority is admitted and its
    // frames are stored: what kept the others out was their certificates.
    stranger_export.kill();
    let member_config = stranger.path().join("member.toml");
    std::fs::write(
        &member_config,
        tls_config(CONFIG, ours.path(), "collectors"),
    )
    .expect("write config");
    let mut member_export = export_process(
        stranger.path(),
        &member_config,
        &endpoint,
        &name,
        "100..104",
        "member",
        &[],
    );
    wait_committed(
        run.path(),
        100,
        200,
        "the export with the run's certificate",
    );
    assert_eq!(committed_frames_of(run.path(), 200), 0);
    let status = read_json(&import_status).expect("import status");
    assert_eq!(
        status["exports"].as_array().map(Vec::len),
        Some(1),
        "{status}"
    );

    for p in [
        &mut member_export,
        &mut plain_export,
        &mut stranger_collector,
        &mut plain_collector,
        &mut import,
    ] {
        p.kill();
    }
    replay.stop(Duration::from_secs(10)).expect("replay stops");
}
