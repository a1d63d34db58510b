//! The viewer's server over HTTP.

use std::time::{Duration, Instant};

use sacnav_eval::{EvalPolicyName, EvalReport, run_eval, run_eval_learned, spl};
use sacnav_policy::{NavNetSpec, policy_bytes_from_checkpoint};
use sacnav_shared::{Config, RunDir};
use serde_json::json;

use crate::{ViewerProcess, drivable, test_set};

/// Plays `episode` as rater `rater` with `keys`, one request a key, and returns the last
/// state.
fn drive(
    viewer: &ViewerProcess,
    rater: &str,
    episode: usize,
    keys: &[sacnav_viewer::Key],
) -> serde_json::Value {
    let start = viewer.call(
        "POST",
        "/api/play",
        Some(json!({"rater": rater, "episode": episode})),
    );
    assert_eq!(start.status, 201, "{}", start.error());
    let state = start.json();
    assert_eq!(state["outcome"], "running");
    assert_eq!(state["step"], 0);
    // A person sees the camera alone: no distance while they drive.
    assert!(state["distance"].is_null(), "{state}");
    let session = state["session"].as_u64().unwrap();
    let mut last = state;
    for (i, key) in keys.iter().enumerate() {
        let reply = viewer.call(
            "POST",
            &format!("/api/sessions/{session}/key"),
            Some(json!({"key": key.name()})),
        );
        assert_eq!(reply.status, 200, "key {i}: {}", reply.error());
        last = reply.json();
        assert_eq!(last["step"], i as u64 + 1);
    }
    last
}

#[test]
fn a_person_drives_an_episode_to_its_goal_scored_as_the_policies_are_and_kept_through_a_sigkill() {
    let dir = tempfile::tempdir().unwrap();
    let config = Config::load(None).unwrap();
    let viewer = ViewerProcess::start(dir.path(), &["--steps-per-second", "1000"]);
    let episodes = drivable(&viewer, &config, 400);
    assert!(
        episodes.len() >= 2,
        "the oracle's keys reach the goal in too few raters' episodes"
    );
    let (episode, keys, expected) = &episodes[0];

    let last = drive(&viewer, "tester", *episode, keys);
    assert_eq!(last["outcome"], "success", "{last}");
    let expected_spl = f64::from(spl(true, expected.shortest_path, expected.path_length));
    assert_eq!(
        last["spl"].as_f64().unwrap().to_bits(),
        expected_spl.to_bits()
    );
    assert_eq!(
        last["distance"].as_f64().unwrap() as f32,
        expected.final_distance
    );

    // The report: `sacnav-eval --json`'s schema, policy `human`, the rater's name, scored as
    // an evaluation of the same episode scores it.
    let run = RunDir::new(dir.path());
    let report_path = run.human_report("test", "stuck", "tester");
    assert_eq!(last["saved"], report_path.display().to_string());
    let text = std::fs::read_to_string(&report_path).unwrap();
    let report: EvalReport = serde_json::from_str(&text).unwrap();
    let mut want = EvalReport::new("human", "test", "stuck", std::slice::from_ref(expected));
    want.rater = Some("tester".into());
    // Compared as written (a float read back from JSON may be a bit off).
    assert_eq!(text, serde_json::to_string_pretty(&want).unwrap());
    assert_eq!(report.sr, 1.0);
    let lines = std::fs::read_to_string(run.human_results("test", "stuck", "tester")).unwrap();
    assert_eq!(lines.lines().count(), 1);
    let line: serde_json::Value = serde_json::from_str(lines.trim()).unwrap();
    let typed: String = keys.iter().map(|k| k.name()).collect();
    assert_eq!(line["keys"], typed);
    assert_eq!(line["steps"], keys.len() as u64);

    // Once is all: the same rater cannot drive it again; the episode is over.
    let again = viewer.call(
        "POST",
        "/api/play",
        Some(json!({"rater": "tester", "episode": episode})),
    );
    assert_eq!(again.status, 409);
    assert!(
        again.error().contains("finished episode"),
        "{}",
        again.error()
    );
    let session = last["session"].as_u64().unwrap();
    let over = viewer.call(
        "POST",
        &format!("/api/sessions/{session}/key"),
        Some(json!({"key": "w"})),
    );
    assert_eq!(over.status, 409);
    assert!(
        over.error().contains("is over (success"),
        "{}",
        over.error()
    );

    // SIGKILL while a second episode is half driven, and a torn line at the file's end (a
    // crash in the middle of an append): the finished episode stays, the torn line is cut.
    let (second, second_keys, second_result) = &episodes[1];
    let half = drive(
        &viewer,
        "tester",
        *second,
        &second_keys[..second_keys.len() / 2],
    );
    assert_eq!(half["outcome"], "running");
    viewer.kill();
    let results = run.human_results("test", "stuck", "tester");
    let mut torn = std::fs::read(&results).unwrap();
    torn.extend_from_slice(b"{\"rater\":\"tester\",\"finished_un");
    std::fs::write(&results, &torn).unwrap();

    let viewer = ViewerProcess::start(dir.path(), &["--steps-per-second", "1000"]);
    let rater = viewer.call("GET", "/api/raters/tester", None).json();
    assert_eq!(rater["finished"].as_array().unwrap().len(), 1, "{rater}");
    assert_eq!(rater["finished"][0]["spec"]["index"], *episode as u64);
    // The half-driven episode was not scored: it is driven again, from its start.
    let last = drive(&viewer, "tester", *second, second_keys);
    assert_eq!(last["outcome"], "success");
    let lines = std::fs::read_to_string(&results).unwrap();
    assert_eq!(lines.lines().count(), 2, "{lines}");
    assert!(lines.ends_with('\n'));
    let mut want = EvalReport::new(
        "human",
        "test",
        "stuck",
        &[expected.clone(), second_result.clone()],
    );
    want.rater = Some("tester".into());
    let text = std::fs::read_to_string(&report_path).unwrap();
    assert_eq!(text, serde_json::to_string_pretty(&want).unwrap());
}

#[test]
fn bad_requests_get_clear_answers() {
    let dir = tempfile::tempdir().unwrap();
    let viewer = ViewerProcess::start(dir.path(), &[]);
    let info = viewer.call("GET", "/api/run", None).json();
    assert_eq!(info["episodes"], 120);
    assert_eq!(info["step_limit"], 500);
    let rater_episodes: Vec<u64> = info["rater_episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["index"].as_u64().unwrap())
        .collect();
    // One episode a home: as many as the test homes, each a different home.
    let homes: std::collections::BTreeSet<u64> = info["rater_episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["home"].as_u64().unwrap())
        .collect();
    assert_eq!(homes.len(), rater_episodes.len());
    assert_eq!(rater_episodes[0], 0);

    let check =
        |method: &str, path: &str, body: Option<serde_json::Value>, status: u16, says: &str| {
            let reply = viewer.call(method, path, body);
            assert_eq!(reply.status, status, "{method} {path}: {}", reply.error());
            assert!(
                reply.error().contains(says),
                "{method} {path}: {:?} does not say {says:?}",
                reply.error()
            );
        };
    check(
        "POST",
        "/api/play",
        Some(json!({"rater": "r", "episode": 9999})),
        404,
        "no episode 9999 in the test set",
    );
    check(
        "POST",
        "/api/play",
        Some(json!({"rater": "r", "episode": 1})),
        404,
        "not in the raters' set",
    );
    check(
        "POST",
        "/api/play",
        Some(json!({"rater": "../x", "episode": 0})),
        400,
        "rater name",
    );
    check(
        "POST",
        "/api/play",
        Some(json!({"rater": "", "episode": 0})),
        400,
        "rater name",
    );
    check(
        "POST",
        "/api/watch",
        Some(json!({"policy": "genius", "episode": 0})),
        400,
        "unknown policy \"genius\"",
    );
    check(
        "POST",
        "/api/watch",
        Some(json!({"policy": "oracle", "episode": 120})),
        404,
        "episodes 0 to 119",
    );
    check(
        "POST",
        "/api/sessions/77/key",
        Some(json!({"key": "w"})),
        404,
        "no session 77",
    );
    check(
        "POST",
        "/api/sessions/x/step",
        None,
        400,
        "not a session number",
    );
    check("GET", "/api/nothing", None, 404, "nothing at /api/nothing");
    let raw = crate::http::request_raw(&viewer.address, "POST", "/api/play", Some(b"{\"rater\": "))
        .unwrap();
    assert_eq!(raw.status, 400);
    assert!(!raw.error().is_empty());

    let play = viewer
        .call(
            "POST",
            "/api/play",
            Some(json!({"rater": "r", "episode": 0})),
        )
        .json();
    let id = play["session"].as_u64().unwrap();
    check(
        "POST",
        &format!("/api/sessions/{id}/key"),
        Some(json!({"key": "q"})),
        400,
        "unknown key \"q\"",
    );
    check(
        "POST",
        &format!("/api/sessions/{id}/step"),
        None,
        400,
        "drives with a key",
    );
    let watch = viewer
        .call(
            "POST",
            "/api/watch",
            Some(json!({"policy": "tgt", "episode": 3})),
        )
        .json();
    let wid = watch["session"].as_u64().unwrap();
    check(
        "POST",
        &format!("/api/sessions/{wid}/key"),
        Some(json!({"key": "w"})),
        400,
        "drives itself",
    );

    // The page itself.
    let page = viewer.call("GET", "/", None);
    assert_eq!(page.status, 200);
    assert!(page.content_type.starts_with("text/html"));
    assert!(String::from_utf8_lossy(&page.body).contains("id=\"play-view\""));
}

#[test]
fn two_tabs_cannot_drive_one_episode_and_a_closed_or_idle_tab_frees_it() {
    let dir = tempfile::tempdir().unwrap();
    let viewer = ViewerProcess::start(dir.path(), &["--idle-s", "1"]);
    let body = json!({"rater": "ann", "episode": 0});
    let first = viewer.call("POST", "/api/play", Some(body.clone()));
    assert_eq!(first.status, 201);
    let id = first.json()["session"].as_u64().unwrap();
    let key = json!({"key": "w"});
    assert_eq!(
        viewer
            .call(
                "POST",
                &format!("/api/sessions/{id}/key"),
                Some(key.clone())
            )
            .status,
        200
    );
    // A second tab on the same episode and rater is refused while the first is open...
    let second = viewer.call("POST", "/api/play", Some(body.clone()));
    assert_eq!(second.status, 409);
    assert!(
        second.error().contains("in another tab"),
        "{}",
        second.error()
    );
    // ...another rater may drive it meanwhile.
    let other = viewer.call(
        "POST",
        "/api/play",
        Some(json!({"rater": "bob", "episode": 0})),
    );
    assert_eq!(other.status, 201);
    // The tab is closed: its session is gone, its episode free again, from its start.
    assert_eq!(
        viewer
            .call("DELETE", &format!("/api/sessions/{id}"), None)
            .status,
        204
    );
    let after = viewer.call(
        "POST",
        &format!("/api/sessions/{id}/key"),
        Some(key.clone()),
    );
    assert_eq!(after.status, 410);
    assert!(after.error().contains("has ended"), "{}", after.error());
    let third = viewer.call("POST", "/api/play", Some(body.clone()));
    assert_eq!(third.status, 201, "{}", third.error());
    assert_eq!(third.json()["step"], 0);
    let id = third.json()["session"].as_u64().unwrap();
    // A tab closed without a word: after the idle time the session ends by itself.
    std::thread::sleep(Duration::from_millis(2500));
    let idle = viewer.call("POST", &format!("/api/sessions/{id}/key"), Some(key));
    assert_eq!(idle.status, 410, "{}", idle.error());
    assert_eq!(viewer.call("POST", "/api/play", Some(body)).status, 201);
    // Nothing was scored.
    let ann = viewer.call("GET", "/api/raters/ann", None).json();
    assert!(ann["finished"].as_array().unwrap().is_empty());
    assert!(ann["report"].is_null());
}

#[test]
fn a_key_storm_is_refused_beyond_the_rate_and_loses_no_step() {
    let dir = tempfile::tempdir().unwrap();
    let viewer = ViewerProcess::start(dir.path(), &["--steps-per-second", "5"]);
    let play = viewer
        .call(
            "POST",
            "/api/play",
            Some(json!({"rater": "storm", "episode": 0})),
        )
        .json();
    let id = play["session"].as_u64().unwrap();
    let started = Instant::now();
    let replies: Vec<crate::http::Reply> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..6)
            .map(|_| {
                s.spawn(|| {
                    (0..15)
                        .map(|_| {
                            viewer.call(
                                "POST",
                                &format!("/api/sessions/{id}/key"),
                                Some(json!({"key": "a"})),
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    let seconds = started.elapsed().as_secs_f64();
    let applied = replies.iter().filter(|r| r.status == 200).count();
    let refused: Vec<_> = replies.iter().filter(|r| r.status == 429).collect();
    assert_eq!(
        applied + refused.len(),
        90,
        "every key is applied or refused"
    );
    assert!(
        !refused.is_empty(),
        "90 keys in {seconds:.2} s and none refused"
    );
    assert!(
        refused[0].error().contains("at most 5 a second"),
        "{}",
        refused[0].error()
    );
    // The bucket: 5 at once, then 5 a second.
    assert!(
        applied as f64 <= 5.0 + 5.0 * seconds + 1.0,
        "{applied} keys applied in {seconds:.2} s"
    );
    // Every applied key is a step, none lost or doubled.
    let state = viewer
        .call("GET", &format!("/api/sessions/{id}"), None)
        .json();
    assert_eq!(state["step"], applied as u64);
}

#[test]
fn watching_a_policy_shows_the_episode_its_evaluation_scores() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[sim]\neval_steps = 15\n";
    let run = RunDir::new(dir.path());
    std::fs::write(run.config_file(), text).unwrap();
    let config = Config::from_toml(text, "test").unwrap();
    sacnav_learner::write_untrained_checkpoint(&config, &run.checkpoints(), 0).unwrap();
    let viewer = ViewerProcess::start(dir.path(), &["--steps-per-second", "1000"]);
    let info = viewer.call("GET", "/api/run", None).json();
    let ckpt = std::fs::read_dir(run.checkpoints())
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let name = format!(
        "checkpoint:learner/checkpoints/{}",
        ckpt.file_name().unwrap().to_str().unwrap()
    );
    let policies: Vec<&str> = info["policies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    assert_eq!(
        policies,
        ["oracle", "tgt", "roomba", "random", name.as_str()]
    );
    assert_eq!(info["step_limit"], 15);

    let specs = test_set(&config);
    let weights = policy_bytes_from_checkpoint(&NavNetSpec::from_config(&config), &ckpt).unwrap();
    for (policy, episode) in [("tgt", 7), (name.as_str(), 2)] {
        let spec = specs[episode];
        let expected = match policy {
            "tgt" => run_eval(&config, EvalPolicyName::Tgt, &[spec], 1).unwrap(),
            _ => run_eval_learned(&config, &weights, &[spec], 1).unwrap(),
        }
        .remove(0);
        let start = viewer.call(
            "POST",
            "/api/watch",
            Some(json!({"policy": policy, "episode": episode})),
        );
        assert_eq!(start.status, 201, "{}", start.error());
        let mut state = start.json();
        assert_eq!(state["mode"], "watch");
        let id = state["session"].as_u64().unwrap();
        let frame = viewer.call("GET", state["frame"].as_str().unwrap(), None);
        assert_eq!(frame.status, 200);
        assert_eq!(frame.content_type, "image/png");
        let (w, h) = png_size(&frame.body);
        assert!(
            w > 2 * h && h >= 160,
            "{w} x {h}: not the panels of a video frame"
        );
        while state["outcome"] == "running" {
            let reply = viewer.call("POST", &format!("/api/sessions/{id}/step"), None);
            assert_eq!(reply.status, 200, "{}", reply.error());
            state = reply.json();
        }
        assert_eq!(state["step"], u64::from(expected.steps), "{policy}");
        assert_eq!(state["outcome"] == "success", expected.success, "{policy}");
        assert_eq!(
            state["distance"].as_f64().unwrap() as f32,
            expected.final_distance,
            "{policy}"
        );
        assert_eq!(
            state["collisions"],
            u64::from(expected.collisions),
            "{policy}"
        );
        let want = f64::from(spl(
            expected.success,
            expected.shortest_path,
            expected.path_length,
        ));
        assert_eq!(
            state["spl"].as_f64().unwrap().to_bits(),
            want.to_bits(),
            "{policy}"
        );
        let after = viewer.call("GET", state["frame"].as_str().unwrap(), None);
        assert_eq!(png_size(&after.body), (w, h));
        assert_ne!(
            after.body, frame.body,
            "the frame did not change over the episode"
        );
    }

    // A person's view is the camera alone, larger than the policy's frames.
    let play = viewer
        .call(
            "POST",
            "/api/play",
            Some(json!({"rater": "r", "episode": 0})),
        )
        .json();
    let view = viewer.call("GET", play["frame"].as_str().unwrap(), None);
    let (w, h) = png_size(&view.body);
    assert_eq!(w.max(h), sacnav_viewer::PLAY_VIEW_SIDE, "{w} x {h}");
}

/// Width and height of a PNG file.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

#[test]
fn a_request_for_another_host_is_refused_so_dns_rebinding_cannot_drive_the_viewer() {
    let dir = tempfile::tempdir().unwrap();
    let viewer = ViewerProcess::start(dir.path(), &[]);
    let port = viewer.address.rsplit(':').next().unwrap().to_string();
    let ask = |host: Option<&str>, method: &str, path: &str, body: Option<serde_json::Value>| {
        let body = body.map(|b| b.to_string().into_bytes());
        crate::http::request_for_host(&viewer.address, host, method, path, body.as_deref()).unwrap()
    };
    // Its own address, by number or as localhost (in any case), is answered.
    for host in [
        viewer.address.clone(),
        format!("localhost:{port}"),
        format!("LocalHost:{port}"),
    ] {
        let reply = ask(Some(&host), "GET", "/api/run", None);
        assert_eq!(reply.status, 200, "Host {host}: {}", reply.error());
        assert_eq!(reply.json()["episodes"], 120);
    }
    // A rebound name, another port, or no Host at all: 403 and a sentence, for the page,
    // the JSON requests and the ones that start or drive a session alike.
    let rebound = format!("attacker.example:{port}");
    let other_port = "127.0.0.1:1".to_string();
    for (host, says) in [
        (Some(rebound.as_str()), "not for host \"attacker.example:"),
        (Some(other_port.as_str()), "not for host \"127.0.0.1:1\""),
        (None, "a request must name its host"),
    ] {
        for (method, path, body) in [
            ("GET", "/", None),
            ("GET", "/api/run", None),
            (
                "POST",
                "/api/watch",
                Some(json!({"policy": "oracle", "episode": 0})),
            ),
            ("POST", "/api/sessions/0/key", Some(json!({"key": "w"}))),
        ] {
            let reply = ask(host, method, path, body);
            assert_eq!(reply.status, 403, "{method} {path} for {host:?}");
            assert!(
                reply.error().contains(says) && reply.error().contains(&viewer.address),
                "{method} {path} for {host:?}: {:?}",
                reply.error()
            );
        }
    }
    // The refused watch started nothing: the first session a request for the viewer's own
    // address starts is its first (sessions are numbered from 1).
    let first = viewer.call(
        "POST",
        "/api/watch",
        Some(json!({"policy": "oracle", "episode": 0})),
    );
    assert_eq!(first.status, 201, "{}", first.error());
    assert_eq!(first.json()["session"], 1);
}
