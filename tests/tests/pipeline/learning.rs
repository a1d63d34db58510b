//! Learning itself: on a tiny navigation task, 1,600 SAC updates of the real pipeline
//! (replay, learned collectors, learner) give a policy that finds the goal far more often
//! than the random one, on homes it never trained in.
//!
//! The task: two small rooms (14–16 m² together), the goal object 1–2 m away in any
//! direction, 40-step episodes, a 32 × 32 camera pooled to 16 × 16, and progress weighted as
//! in `configs/easy.toml`. Finding the goal there needs the observations (where is the goal
//! object?) and the reward (which way is progress?). With the actor's head cut from the
//! encoder's features, or with the reward zeroed, 1,200 updates evaluate at SR 0.000: the
//! policy stays near maximum entropy and its mean action is one fixed twist. The real
//! pipeline reached 0.71 (random: 0.15). The policy must also lean on what it sees: with the
//! goal mask blanked in its input (`sacnav-eval --blank mask`) its success rate must fall by
//! at least 0.25 (it fell to 0.04).

use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use sacnav_shared::RunDir;
use sacnav_tests::bin;

use crate::learner_run::LearnerRun;

/// Updates the learner makes before its policy is evaluated: about 2 minutes on two free
/// cores. In the runs that chose the task, with actions scaled by ±0.5 m/s and clipped to
/// [−0.1, 0.5], the held-out success rate was 0.0–0.05 up to 450 updates, 0.3 at 800 and
/// 0.65–0.71 at 1,100–1,200 (the random policy's: 0.15). With the actor's [−1, 1] mapped onto
/// [−0.1, 0.5] it learns later: 0.392 after 1,200 updates in one run of the whole test suite,
/// hence 1,600.
pub const UPDATES: u64 = 1600;

/// The tiny task, and a learner set up for quick credit assignment on it: short crops
/// (8 steps, so an update takes about half the time of the default 20), γ = 0.9 for
/// 40-step episodes, a faster learning rate and target update, and no collision penalty (so
/// that spinning in place, which avoids every collision, is not the first thing it learns).
pub const TINY_TASK: &str = r#"
[layout]
width = 32
height = 32

[home]
rooms_min = 2
rooms_max = 2
area_min = 14.0
area_max = 16.0
second_floor_chance = 0.0

[sim]
min_start_distance = 1.0
max_start_distance = 2.0
collect_steps = 40
eval_steps = 40
progress_weight = 1.0
collision_penalty = 0.0

[replay]
capacity_mib = 256
shard_count = 1
status_interval_ms = 200

[sampler]
crop_len = 8

[learner]
image_scale = 2
initial_alpha = 0.01
lr = 0.001
gamma = 0.9
tau = 0.01
min_stored_steps = 1000
publish_every = 25
checkpoint_every = 400
"#;

/// Success rate of `policy` (with `extra` arguments) on the validation homes, 10 episodes per
/// floor; `name` names its report in `out`.
fn success_rate(config: &Path, policy: &str, extra: &[&OsStr], name: &str, out: &Path) -> f64 {
    let json = out.join(format!("{name}.json"));
    let mut cmd = Command::new(bin("sacnav-eval"));
    cmd.args(["--policy", policy, "--split", "validation"])
        .args(["--episodes-per-floor", "10", "--pictures", "0", "--config"])
        .arg(config)
        .arg("--json")
        .arg(&json)
        .args(extra);
    let output = cmd.output().expect("run sacnav-eval");
    assert!(
        output.status.success(),
        "sacnav-eval --policy {policy}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).expect("eval json")).expect("eval JSON");
    assert!(
        report["episodes"].as_u64() >= Some(100),
        "too few episodes: {report}"
    );
    report["sr"].as_f64().expect("sr")
}

#[test]
fn a_thousand_updates_on_a_tiny_task_find_the_goal_far_more_often_than_random() {
    let run = LearnerRun::start(TINY_TASK);
    let mut collector = run.spawn(
        "sacnav-collector",
        &["--source", "sim", "--policy", "learned", "--envs", "8"],
    );
    let updates = UPDATES.to_string();
    let mut learner = run.spawn("sacnav-learner", &["run", "--updates", &updates]);
    let (status, out) = learner
        .wait_timeout(Duration::from_secs(900))
        .expect("the learner finishes its updates");
    let (_, collected) = collector
        .stop(Duration::from_secs(20))
        .expect("the collector stops");
    assert!(status.success(), "learner: {out}\ncollector: {collected}");

    let checkpoints = RunDir::new(&run.run_dir).checkpoints();
    let config = run.run_dir.join("tiny.toml");
    std::fs::write(&config, TINY_TASK).expect("config");
    let random = success_rate(&config, "random", &[], "random", &run.run_dir);
    let learned_args = [OsStr::new("--checkpoint"), checkpoints.as_os_str()];
    let learned = success_rate(&config, "learned", &learned_args, "learned", &run.run_dir);
    let blind_args = [
        &learned_args[..],
        &[OsStr::new("--blank"), OsStr::new("mask")],
    ]
    .concat();
    let blind = success_rate(&config, "learned", &blind_args, "blank-mask", &run.run_dir);
    eprintln!(
        "tiny task, validation homes: learned SR {learned:.3}, with the goal mask blanked \
         {blind:.3}, random {random:.3}"
    );
    assert!(
        learned >= random + 0.25 && learned >= 2.0 * random,
        "after {UPDATES} updates the learned policy's success rate is {learned:.3}, \
         the random policy's {random:.3}\nlearner: {out}"
    );
    // What it learned is to drive to the goal it sees: without the goal mask it fails.
    assert!(
        blind <= learned - 0.25,
        "the learned policy barely needs the goal mask: SR {learned:.3}, {blind:.3} without it"
    );
}
