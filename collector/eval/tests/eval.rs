//! Evaluation: SPL on hand-made cases, the oracle and the baselines on the test split,
//! determinism, and clear errors for bad arguments.

#![allow(clippy::unwrap_used)]

use sacnav_eval::{EvalPolicyName, EvalReport, episode_set, run_eval, soft_spl, spl};
use sacnav_shared::Config;
use sacnav_sim::home::Split;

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
            .values()
            .map(|g| g.episodes)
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

#[test]
fn a_learner_checkpoint_is_evaluated_deterministically() {
    use sacnav_learner::{Sac, SacConfig, select_device};
    use sacnav_policy::NavNetSpec;
    use sacnav_shared::write_checkpoint;
    let dir = tempfile::tempdir().unwrap();
    let text = "[sim]\neval_steps = 15\n";
    let config_path = dir.path().join("eval.toml");
    std::fs::write(&config_path, text).unwrap();
    let config = Config::from_toml(text, "test").unwrap();
    // A checkpoint as `sacnav-learner run` writes it, of an untrained network.
    let spec = NavNetSpec::from_config(&config);
    let device = select_device("flex").unwrap();
    let sac_config = SacConfig {
        hidden: spec.hidden.clone(),
        ..SacConfig::default()
    };
    let encoder = spec.encoder.clone();
    let sac = Sac::new(sac_config, 2, &device, 3, |d, _| encoder.init(d));
    let root = dir.path().join("run").join("learner").join("checkpoints");
    write_checkpoint(&root, 0, 1, |d| sac.save(d)).unwrap();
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
