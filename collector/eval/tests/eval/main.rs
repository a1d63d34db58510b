//! Evaluation: SPL on hand-made cases, the oracle and the baselines on the test split,
//! determinism, clear errors for bad arguments, and episode videos.

#![allow(clippy::unwrap_used)]

mod gif_files;
mod peer_curves;
mod videos;

use sacnav_eval::{
    EpisodeSpec, EvalPolicy, EvalPolicyName, EvalReport, FinalReport, HeldOutPoint, OraclePolicy,
    SR_THRESHOLDS, TgtPolicy, TimeToSr, episode_set, run_eval, soft_spl, spl,
};
use sacnav_shared::{Config, FrameHeader};
use sacnav_sim::home::Split;
use sacnav_sim::{Env, EpisodeMode, StepInfo};

/// A command for this crate's `sacnav-eval` binary.
fn eval_command() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_sacnav-eval"))
}

/// Fails the test with the command's error output unless it succeeded.
fn assert_success(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn spl_of_hand_made_cases() {
    // A straight corridor driven exactly: SPL 1.
    assert_eq!(spl(true, 6.0, 6.0), 1.0);
    // Twice the shortest path: 0.5; a failure: 0, however short the path.
    assert_eq!(spl(true, 6.0, 12.0), 0.5);
    assert_eq!(spl(false, 6.0, 6.0), 0.0);
    // A path "shorter" than the shortest one (grid rounding) is capped at 1.
    assert_eq!(spl(true, 6.0, 5.5), 1.0);
    // Soft SPL: half the distance covered on the shortest path.
    assert!((soft_spl(6.0, 3.0, 3.0) - 0.5).abs() < 1e-6);
    assert_eq!(soft_spl(6.0, 9.0, 20.0), 0.0);
}

#[test]
fn time_to_sr_takes_the_first_evaluation_at_or_above_each_threshold() {
    let point = |minutes: f64, sr: f64, updates: u64| HeldOutPoint {
        sr,
        spl: sr / 2.0,
        updates,
        frames: updates * 400,
        unix_s: 1000.0 + 60.0 * minutes,
        checkpoint: format!("ckpt-{updates}").into(),
        best: false,
        report: EvalReport::new("learned", "validation", "stuck", &[]),
    };
    // Out of time order on purpose: the earliest in time counts, not the first line.
    let points = [
        point(30.0, 0.65, 3000),
        point(10.0, 0.2, 1000),
        point(20.0, 0.5, 2000),
        point(40.0, 0.4, 4000),
    ];
    let times = TimeToSr::of_run(&points, 1000.0);
    assert_eq!(
        times.iter().map(|t| t.sr).collect::<Vec<_>>(),
        SR_THRESHOLDS
    );
    let reached: Vec<_> = times
        .iter()
        .map(|t| t.reached.as_ref().map(|r| (r.minutes, r.frames, r.updates)))
        .collect();
    assert_eq!(
        reached,
        [
            Some((20.0, 800_000, 2000)),
            Some((20.0, 800_000, 2000)),
            Some((30.0, 1_200_000, 3000))
        ]
    );
    let never = TimeToSr::of_run(&points[1..2], 1000.0);
    assert!(never.iter().all(|t| t.reached.is_none()));
    let table = TimeToSr::markdown(&times);
    assert!(
        table.contains("| ≥ 0.6 | 30.0 | 1200000 | 3000 | 0.650 |"),
        "{table}"
    );
    assert!(TimeToSr::markdown(&never).contains("| ≥ 0.3 | not reached |"));
}

#[test]
fn the_oracle_solves_the_test_split_and_tgt_beats_roomba() {
    let config = Config::load(None).unwrap();
    let specs = episode_set(Split::Test, 10, &config.home);
    assert_eq!(specs.len(), 120, "12 test floors × 10 episodes");
    let oracle = run_eval(&config, EvalPolicyName::Oracle, &specs, 2).unwrap();
    assert!(
        oracle.iter().all(|r| r.success),
        "the oracle failed an episode"
    );
    let report = EvalReport::new("oracle", "test", "stuck", &oracle);
    assert!(report.spl > 0.9, "oracle SPL {}", report.spl);
    assert!(
        oracle
            .iter()
            .all(|r| r.start_distance <= 15.0 && r.steps <= 500)
    );
    let tgt = EvalReport::new(
        "tgt",
        "test",
        "stuck",
        &run_eval(&config, EvalPolicyName::Tgt, &specs, 2).unwrap(),
    );
    let roomba = EvalReport::new(
        "roomba",
        "test",
        "stuck",
        &run_eval(&config, EvalPolicyName::Roomba, &specs, 2).unwrap(),
    );
    assert!(
        tgt.sr > roomba.sr && tgt.spl > roomba.spl,
        "tgt {} / {} vs roomba {} / {}",
        tgt.sr,
        tgt.spl,
        roomba.sr,
        roomba.spl
    );
    assert_eq!(tgt.episodes, 120);
    assert_eq!(
        roomba
            .by_distance
            .iter()
            .map(|d| d.group.episodes)
            .sum::<usize>(),
        120
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let config = Config::load(None).unwrap();
    let specs = episode_set(Split::Test, 2, &config.home);
    for policy in [
        EvalPolicyName::Roomba,
        EvalPolicyName::Tgt,
        EvalPolicyName::Random,
    ] {
        let a = run_eval(&config, policy, &specs, 1).unwrap();
        let b = run_eval(&config, policy, &specs, 2).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "{policy:?}"
        );
        assert!(
            a.iter().all(|r| r.steps >= 1 && r.steps <= 500),
            "{policy:?}: an episode did not run to completion"
        );
    }
}

/// Every step of `spec` driven by `policy` in `env`; with `render`, each step's frame is also
/// rendered and written, as a collector does.
fn drive(
    env: &mut Env,
    spec: &EpisodeSpec,
    policy: &mut dyn EvalPolicy,
    render: bool,
) -> Vec<StepInfo> {
    env.reset_home(spec.home, Some(spec.floor), spec.seed)
        .unwrap();
    policy.begin(env);
    let mut body = vec![0u64; env.layout().body_bytes() / 8];
    let mut header = FrameHeader::new(env.layout());
    let mut steps = Vec::new();
    while env.running() {
        let action = policy.act(env);
        steps.push(env.step(action).unwrap());
        if render {
            assert!(
                env.write_frame(0, 0, &mut header, bytemuck::cast_slice_mut(&mut body))
                    .unwrap()
            );
        }
    }
    steps
}

#[test]
fn turning_the_camera_on_changes_no_episode() {
    // One success rule for every policy: rendering the camera (as the learned policy's
    // episodes do) must not change a pose, a reward or an outcome.
    let config = Config::load(None).unwrap();
    let specs = episode_set(Split::Validation, 2, &config.home);
    let mut blind = Env::new(&config, EpisodeMode::Eval);
    let mut seeing = Env::new(&config, EpisodeMode::Eval);
    seeing.enable_camera().unwrap();
    let (mut successes, mut failures) = (0, 0);
    for spec in &specs {
        for policy in [EvalPolicyName::Oracle, EvalPolicyName::Tgt] {
            let make = || -> Box<dyn EvalPolicy> {
                match policy {
                    EvalPolicyName::Oracle => Box::new(OraclePolicy::new(&config.sim)),
                    _ => Box::new(TgtPolicy::new(&config.sim)),
                }
            };
            let a = drive(&mut blind, spec, make().as_mut(), false);
            let b = drive(&mut seeing, spec, make().as_mut(), true);
            assert_eq!(
                a.len(),
                b.len(),
                "episode {}: step counts differ",
                spec.index
            );
            for (x, y) in a.iter().zip(&b) {
                let bits = |i: &StepInfo| {
                    [i.pose.x, i.pose.y, i.pose.yaw, i.reward, i.distance].map(f32::to_bits)
                };
                assert_eq!(bits(x), bits(y), "episode {} step {}", spec.index, x.step);
                assert_eq!(
                    (x.success, x.truncated, x.collision),
                    (y.success, y.truncated, y.collision),
                    "episode {} step {}",
                    spec.index,
                    x.step
                );
            }
            match a.last().is_some_and(|i| i.success) {
                true => successes += 1,
                false => failures += 1,
            }
        }
    }
    // Both outcomes were compared.
    assert!(
        successes >= specs.len() && failures >= 1,
        "{successes} successes, {failures} failures"
    );
}

#[test]
fn bad_arguments_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = eval_command().args(args).output().unwrap();
        assert!(!out.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert!(run(&["--policy", "genius"]).contains("unknown policy"));
    assert!(run(&["--policy", "learned"]).contains("--checkpoint"));
    let missing = dir.path().join("nowhere");
    assert!(
        run(&[
            "--policy",
            "learned",
            "--checkpoint",
            missing.to_str().unwrap()
        ])
        .contains("does not exist")
    );
    assert!(run(&["--policy", "oracle", "--episodes-per-floor", "0"]).contains("empty"));
    assert!(run(&["--policy", "oracle", "--mode", "bouncy"]).contains("unknown mode"));
    assert!(run(&["--policy", "oracle", "--split", "holdout"]).contains("unknown split"));
    // And a good run writes its JSON, pictures and index page.
    let json = dir.path().join("r.json");
    let out_dir = dir.path().join("pics");
    let out = eval_command()
        .args([
            "--policy",
            "roomba",
            "--episodes-per-floor",
            "1",
            "--pictures",
            "2",
            "--json",
        ])
        .arg(&json)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_success(&out);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for key in [
        "policy",
        "split",
        "mode",
        "episodes",
        "sr",
        "spl",
        "soft_spl",
        "collisions_per_episode",
        "by_class",
        "by_distance",
    ] {
        assert!(report.get(key).is_some(), "report misses {key}");
    }
    assert_eq!(report["episodes"], 12);
    assert!(out_dir.join("episode-000.png").is_file() && out_dir.join("episode-001.png").is_file());
    let index = std::fs::read_to_string(out_dir.join("index.md")).unwrap();
    assert!(
        index.contains("| roomba | test | stuck | 12 |") && index.contains("episode-001.png"),
        "{index}"
    );
}

/// On a terminal (a pseudo-terminal made by util-linux's `script`) the evaluation draws a
/// progress bar of its episodes; with standard error in a pipe, as in a log, it writes none.
#[test]
fn evaluation_shows_progress_on_a_terminal_only() {
    let eval = env!("CARGO_BIN_EXE_sacnav-eval");
    let args = "--policy tgt --episodes-per-floor 2 --threads 1";
    let out = std::process::Command::new("script")
        .args(["--quiet", "--return", "--command"])
        .arg(format!("{eval} {args}"))
        .arg("/dev/null")
        .env("COLUMNS", "100")
        .output()
        .expect("util-linux's script runs");
    assert_success(&out);
    let terminal = String::from_utf8_lossy(&out.stdout);
    // The bar ends at the episode set's size (12 test floors, 2 episodes each), with a rate
    // and the time left, and is cleared before the report's table.
    assert!(terminal.contains("/24 episodes, "), "{terminal}");
    assert!(
        terminal.contains("/s, ") && terminal.contains(" left"),
        "{terminal}"
    );
    assert!(
        terminal.contains("| tgt | test | stuck | 24 |"),
        "{terminal}"
    );

    let out = eval_command().args(args.split(' ')).output().unwrap();
    assert_success(&out);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        !log.contains("episodes, "),
        "a progress bar in a pipe: {log}"
    );
    assert!(log.contains("24 episodes in"), "{log}");
}

/// Writes checkpoint `updates` of an untrained learner of `config` into `root`.
fn write_untrained_checkpoint(config: &Config, root: &std::path::Path, updates: u64) {
    sacnav_learner::write_untrained_checkpoint(config, root, updates).unwrap();
}

#[test]
fn a_learner_checkpoint_is_evaluated_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[sim]\neval_steps = 15\n";
    let config_path = dir.path().join("eval.toml");
    std::fs::write(&config_path, text).unwrap();
    let config = Config::from_toml(text, "test").unwrap();
    // A checkpoint as `sacnav-learner run` writes it, of an untrained network.
    let root = dir.path().join("run").join("learner").join("checkpoints");
    write_untrained_checkpoint(&config, &root, 0);
    let eval = |threads: &str, json: &std::path::Path| {
        eval_command()
            .args(["--policy", "learned", "--episodes-per-floor", "1"])
            .arg("--checkpoint")
            .arg(dir.path().join("run"))
            .arg("--config")
            .arg(&config_path)
            .args(["--threads", threads, "--json"])
            .arg(json)
            .output()
            .unwrap()
    };
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    for (threads, json) in [("1", &a), ("2", &b)] {
        let out = eval(threads, json);
        assert_success(&out);
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&a).unwrap()).unwrap();
    assert_eq!(report["policy"], "learned");
    assert_eq!(report["episodes"], 12);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // A directory without a complete checkpoint is refused by name.
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = eval_command()
        .args(["--policy", "learned", "--checkpoint"])
        .arg(&empty)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no complete checkpoint"));
}

/// A command for this crate's `sacnav-report` binary on the run directory `run`.
fn report_command(subcommand: &str, run: &std::path::Path) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_sacnav-report"));
    c.arg(subcommand).arg("--dir").arg(run);
    c
}

/// Writes the fields of the replay's status that a progress sample reads.
fn write_status(run: &sacnav_shared::RunDir, frames: u64, success: f64, ret: f64) {
    let status = serde_json::json!({
        "state": "running",
        "frames": frames,
        "episodes": frames / 100,
        "recent_success_rate": success,
        "recent_mean_return": ret,
    });
    std::fs::write(run.status_json(), status.to_string()).unwrap();
}

/// Whether the RGB picture holds a pixel of `color`.
fn has_color(rgb: &[u8], color: [u8; 3]) -> bool {
    rgb.chunks_exact(3).any(|p| p == color)
}

#[test]
fn a_chart_of_a_whole_study_gives_every_line_its_own_colour() {
    use sacnav_eval::{BAND_CHART_SIZE, BandChart, BandPoint, BandSeries, band_color};
    // Table 1's study: seven arms and four baselines on three distance ranges.
    let lines = 11;
    let colors: Vec<[u8; 3]> = (0..lines).map(band_color).collect();
    for (i, c) in colors.iter().enumerate() {
        assert!(!colors[..i].contains(c), "line {i} repeats {c:?}");
    }
    let chart = BandChart {
        title: "SPL by start distance".into(),
        x_label: "m".into(),
        y_label: "SPL".into(),
        x_categories: vec!["0-5".into(), "5-10".into(), "10-15".into()],
        series: (0..lines)
            .map(|i| BandSeries {
                name: format!("line {i}"),
                points: (0..3)
                    .map(|x| {
                        let y = 0.05 + 0.08 * i as f64 + 0.01 * x as f64;
                        BandPoint {
                            x: f64::from(x),
                            y,
                            lo: y - 0.02,
                            hi: y + 0.02,
                        }
                    })
                    .collect(),
            })
            .collect(),
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chart.png");
    chart.write_png(&path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!((info.width, info.height), BAND_CHART_SIZE);
    for (i, &color) in colors.iter().enumerate() {
        assert!(
            has_color(&rgb[..info.buffer_size()], color),
            "line {i}'s {color:?} is not in the chart"
        );
    }
}

#[test]
fn a_training_report_evaluates_checkpoints_and_draws_the_curve() {
    use sacnav_eval::{CURVE_SIZE, HeldOutPoint};
    use sacnav_shared::RunDir;
    let dir = tempfile::tempdir().unwrap();
    let run = RunDir::new(dir.path().join("run"));
    run.create().unwrap();
    // The run's config, as the replay writes it: short evaluation episodes.
    let text = "[sim]\neval_steps = 15\n";
    std::fs::write(run.config_file(), text).unwrap();
    let config = Config::from_toml(text, "test").unwrap();
    let run_ok = |c: &mut std::process::Command| {
        let out = c.output().unwrap();
        assert_success(&out);
        String::from_utf8_lossy(&out.stdout).into_owned()
    };

    // Held-out evaluations need a checkpoint.
    write_status(&run, 1000, 0.0, -1.5);
    let out = report_command("heldout", run.root()).output().unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no complete checkpoint"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Training: progress samples and two held-out evaluations, of checkpoints 250 and 500.
    for (frames, updates, success, ret) in [(1000, 250, 0.1, -1.2), (2000, 500, 0.3, -0.4)] {
        write_status(&run, frames, success, ret);
        run_ok(&mut report_command("sample", run.root()));
        write_untrained_checkpoint(&config, &run.checkpoints(), updates);
        let said = run_ok(report_command("heldout", run.root()).args([
            "--episodes-per-floor",
            "1",
            "--threads",
            "2",
        ]));
        assert!(said.contains(&format!("update {updates}")), "{said}");
    }
    write_status(&run, 3000, 0.5, 0.6);
    run_ok(&mut report_command("sample", run.root()));
    let points: Vec<HeldOutPoint> = sacnav_eval::read_json_lines(&run.heldout_file()).unwrap();
    assert_eq!(
        points
            .iter()
            .map(|p| (p.updates, p.frames))
            .collect::<Vec<_>>(),
        [(250, 1000), (500, 2000)]
    );
    assert_eq!(points[0].report.split, "validation");
    assert_eq!(points[0].report.episodes, 12);
    // The same checkpoint on the same episodes gives the same report.
    let again = run_ok(report_command("heldout", run.root()).args([
        "--episodes-per-floor",
        "1",
        "--threads",
        "1",
    ]));
    assert!(again.contains("update 500"), "{again}");
    let points: Vec<HeldOutPoint> = sacnav_eval::read_json_lines(&run.heldout_file()).unwrap();
    assert_eq!(points[2].report, points[1].report);

    // The final table: the learned policy and every baseline on the same test episodes.
    run_ok(report_command("final", run.root()).args([
        "--episodes-per-floor",
        "1",
        "--pictures",
        "2",
        "--videos",
        "1",
    ]));
    let final_report: FinalReport =
        serde_json::from_slice(&std::fs::read(run.final_json()).unwrap()).unwrap();
    let finals = &final_report.reports;
    // The untrained checkpoints reached no threshold, and the report says so.
    assert_eq!(final_report.time_to_sr.len(), SR_THRESHOLDS.len());
    assert!(final_report.time_to_sr.iter().all(|t| t.reached.is_none()));
    // The untrained checkpoints score alike, so the first one stays the best; the newest is
    // evaluated beside it.
    assert_eq!(
        finals.iter().map(|r| r.policy.as_str()).collect::<Vec<_>>(),
        [
            "learned",
            "learned-last",
            "random",
            "roomba",
            "tgt",
            "oracle"
        ]
    );
    assert_eq!(
        sacnav_shared::complete_checkpoints(&run.best_checkpoints()).unwrap(),
        [run.best_checkpoints().join("ckpt-000000000250")]
    );
    assert!(points[0].best && !points[1].best && !points[2].best);
    assert!(finals.iter().all(|r| r.episodes == 12 && r.split == "test"));
    assert!(run.report_episodes().join("episode-001.png").is_file());
    assert!(run.report_episodes().join("episode-000.gif").is_file());
    assert!(!run.report_episodes().join("episode-001.gif").exists());

    // A crash in the middle of a line leaves a last line without its newline: left out.
    let mut progress = std::fs::read(run.progress_file()).unwrap();
    progress.extend_from_slice(b"{\"unix_s\":17");
    std::fs::write(run.progress_file(), &progress).unwrap();
    let said = run_ok(&mut report_command("build", run.root()));
    assert!(
        said.contains(
            "3 progress samples, 3 held-out evaluations, 6 policies in the final table, 2 episode pictures, 1 video"
        ),
        "{said}"
    );

    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(run.curve_png()).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!((info.width, info.height), CURVE_SIZE);
    for color in [
        sacnav_eval::HELD_OUT_SR_COLOR,
        sacnav_eval::HELD_OUT_SPL_COLOR,
        sacnav_eval::COLLECTORS_COLOR,
    ] {
        assert!(
            has_color(&rgb[..info.buffer_size()], color),
            "no {color:?} in the curve"
        );
    }

    let index = std::fs::read_to_string(run.report_index()).unwrap();
    for needle in [
        "![learning curve](curve.png)",
        "| learned | test | stuck | 12 |",
        "| learned-last | test | stuck | 12 |",
        "| oracle | test | stuck | 12 |",
        "episodes/episode-000.png",
        "![episode-000.gif](episodes/episode-000.gif)",
        "## Time to a held-out success rate",
        "| ≥ 0.5 | not reached |",
    ] {
        assert!(
            index.contains(needle),
            "index.md misses {needle:?}:\n{index}"
        );
    }
    let at = |needle: &str| {
        index
            .find(needle)
            .unwrap_or_else(|| panic!("no {needle:?} in\n{index}"))
    };
    // Held-out rows in training order, distance rows nearest first.
    assert!(at("| 250 | 1000 |") < at("| 500 | 2000 |"));
    assert!(at("| 0-5 |") < at("| 5-10 |") && at("| 5-10 |") < at("| 10-15 |"));

    // People's episodes (as `sacnav-viewer` keeps them) beside the policies on the same
    // episodes: here a "rater" who drove the first 3 test episodes as the oracle does.
    assert!(!index.contains("## People"));
    let specs = episode_set(Split::Test, 1, &config.home);
    let driven = run_eval(&config, EvalPolicyName::Oracle, &specs[..3], 1).unwrap();
    let mut human = EvalReport::new("human", "test", "stuck", &driven);
    human.rater = Some("t".into());
    std::fs::create_dir_all(run.human("test", "stuck")).unwrap();
    std::fs::write(
        run.human_report("test", "stuck", "t"),
        serde_json::to_string(&human).unwrap(),
    )
    .unwrap();
    let said = run_ok(&mut report_command("build", run.root()));
    assert!(said.ends_with("1 video, 1 rater\n"), "{said}");
    let index = std::fs::read_to_string(run.report_index()).unwrap();
    let numbers = format!("| 3 | {:.3} | {:.3} |", human.sr, human.spl);
    let human_row = format!("| human: t {numbers}");
    let oracle_row = format!("| oracle, same episodes {numbers}");
    for needle in [
        "## People",
        &human_row,
        &oracle_row,
        "| learned, same episodes | 3 |",
    ] {
        assert!(
            index.contains(needle),
            "index.md misses {needle:?}:\n{index}"
        );
    }

    // A damaged line that is not the last is an error naming the file and the line.
    let lines = std::fs::read_to_string(run.heldout_file()).unwrap();
    let damaged: Vec<&str> = lines
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 1 { "{\"sr\":" } else { l })
        .collect();
    std::fs::write(run.heldout_file(), damaged.join("\n") + "\n").unwrap();
    let out = report_command("build", run.root()).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("heldout.jsonl, line 2"), "{err}");
}
