//! The navigation environment: reward terms on scripted moves, success, frames, determinism.

use sacnav_shared::{Config, FrameFlags, FrameHeader, validate_frame};
use sacnav_sim::{Env, EpisodeMode, StepInfo, wrap_angle};

fn env() -> Env {
    Env::new(&Config::load(None).unwrap(), EpisodeMode::Eval)
}

/// Follows the distance field down to the goal, then turns to face it.
fn oracle(env: &Env) -> [f32; 2] {
    let obs = env.observation().unwrap();
    let p = obs.pose;
    let target_yaw = if obs.distance <= 0.0 {
        let g = env
            .goal_centers()
            .into_iter()
            .min_by(|a, b| {
                ((a[0] - p.x).hypot(a[1] - p.y)).total_cmp(&(b[0] - p.x).hypot(b[1] - p.y))
            })
            .unwrap();
        (g[1] - p.y).atan2(g[0] - p.x)
    } else {
        let mut best = (f32::INFINITY, p.yaw);
        for k in 0..24 {
            let a = k as f32 * std::f32::consts::TAU / 24.0;
            let q = [p.x + 0.3 * a.cos(), p.y + 0.3 * a.sin()];
            let clear = [0.1f32, 0.2, 0.3, 0.45]
                .iter()
                .all(|&r| env.is_navigable([p.x + r * a.cos(), p.y + r * a.sin()]));
            if !clear {
                continue;
            }
            if let Some(d) = env.distance_at(q)
                && d < best.0
            {
                best = (d, a);
            }
        }
        best.1
    };
    let err = wrap_angle(target_yaw - p.yaw);
    let w = (err / 0.25).clamp(-1.5, 1.5);
    let v = if err.abs() < 0.2 && obs.distance > 0.0 {
        0.4
    } else {
        0.0
    };
    [v, w]
}

#[test]
fn reward_terms_follow_the_paper_on_scripted_moves() {
    let mut env = env();
    env.reset(3).unwrap();
    // Standing still: only the step penalty.
    let still = env.step([0.0, 0.0]).unwrap();
    assert!(!still.collision);
    assert_eq!(still.reward_parts.progress, 0.0);
    assert_eq!(still.reward_parts.step, -0.01);
    assert_eq!(still.reward, -0.01);
    // Driving straight until something stops the robot.
    let mut prev = still.distance;
    let mut collided = None;
    for _ in 0..200 {
        let info = env.step([0.5, 0.0]).unwrap();
        let p = info.reward_parts;
        assert!((p.progress - 0.1 * (prev - info.distance)).abs() < 1e-6);
        assert_eq!(p.collision, if info.collision { -0.05 } else { 0.0 });
        assert!((info.reward - (p.collision + p.step + p.progress + p.success)).abs() < 1e-6);
        prev = info.distance;
        if info.collision {
            collided = Some(info);
            break;
        }
        if info.success {
            break;
        }
    }
    if let Some(c) = collided {
        assert_eq!(c.reward_parts.collision, -0.05);
    }
}

#[test]
fn reward_weights_come_from_the_config() {
    let text = "[sim]\nprogress_weight = 1.0\ncollision_penalty = -0.5\nstep_penalty = 0.0\nsuccess_bonus = 10.0\n";
    let mut env = Env::new(&Config::from_toml(text, "t").unwrap(), EpisodeMode::Eval);
    env.reset(3).unwrap();
    assert_eq!(env.step([0.0, 0.0]).unwrap().reward, 0.0, "no step penalty");
    let mut prev = env.observation().unwrap().distance;
    let mut moved = false;
    for _ in 0..200 {
        let info = env.step([0.5, 0.0]).unwrap();
        let p = info.reward_parts;
        assert!((p.progress - (prev - info.distance)).abs() < 1e-6);
        assert_eq!(p.collision, if info.collision { -0.5 } else { 0.0 });
        assert_eq!(p.success, if info.success { 10.0 } else { 0.0 });
        moved |= p.progress != 0.0;
        prev = info.distance;
        if info.done() {
            break;
        }
    }
    assert!(moved, "driving straight never changed the distance");
    let e = Config::from_toml("[sim]\ncollision_penalty = 0.5\n", "t").unwrap_err();
    assert!(
        e.to_string().starts_with("sim.collision_penalty = 0.5"),
        "{e}"
    );
}

#[test]
fn following_the_distance_field_reaches_the_goal_and_ends_the_episode() {
    let mut env = env();
    let mut successes = 0;
    for seed in 0..10 {
        let start = env.reset(seed).unwrap();
        assert!(
            start.start_distance >= 1.0 && start.start_distance <= 15.0,
            "{start:?}"
        );
        let mut last: Option<StepInfo> = None;
        while let Some(info) = env.step(oracle(&env)) {
            last = Some(info);
            if info.done() {
                break;
            }
        }
        let last = last.unwrap();
        if last.success {
            successes += 1;
            assert_eq!(last.reward_parts.success, 1.0);
            assert!(!last.truncated);
            assert!(
                env.step([0.0, 0.0]).is_none(),
                "the episode must end on success"
            );
            assert!(
                env.path_length() >= start.start_distance * 0.9,
                "path shorter than the geodesic distance"
            );
        } else {
            assert!(last.truncated && last.step == 499);
        }
    }
    assert!(
        successes >= 8,
        "the oracle reached only {successes} of 10 goals"
    );
}

#[test]
fn frames_carry_the_observation_action_and_reward() {
    let config = Config::load(None).unwrap();
    let mut env = Env::new(&config, EpisodeMode::Collect);
    env.reset(11).unwrap();
    let mut storage = vec![0u64; config.layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let mut h = FrameHeader::default();
    assert!(
        !env.write_frame(4, 9, &mut h, body).unwrap(),
        "no frame before the first step"
    );
    let mut steps = 0;
    loop {
        let obs = env.observation().unwrap().clone();
        let info = env.step([0.3, 0.4]).unwrap();
        assert!(env.write_frame(4, 9, &mut h, body).unwrap());
        validate_frame(&config.layout, 4, &h, body).unwrap();
        assert_eq!((h.episode_id, h.step), (9, steps));
        assert_eq!(h.has(FrameFlags::EPISODE_START), steps == 0);
        assert_eq!(h.has(FrameFlags::COLLISION), info.collision);
        assert_eq!(h.action, info.action);
        assert_eq!(h.reward, info.reward);
        assert_eq!(h.pose, [obs.pose.x, obs.pose.y, obs.pose.yaw]);
        assert_eq!(
            config.layout.body(body).lidar().unwrap(),
            obs.lidar.as_slice()
        );
        assert!(
            config
                .layout
                .body(body)
                .rgb()
                .unwrap()
                .iter()
                .all(|&b| b == 0)
        );
        steps += 1;
        if info.done() {
            assert!(h.has(FrameFlags::TRUNCATED) || h.has(FrameFlags::TERMINAL));
            break;
        }
    }
    assert!(
        steps <= 100,
        "collect episodes end at 100 steps, ran {steps}"
    );
}

#[test]
fn rollouts_are_byte_identical_for_a_seed() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, name: &str| {
        let path = dir.path().join(name);
        let out = super::run::sim_command()
            .args(["rollout", "--seed", seed, "--steps", "150", "--json"])
            .arg(&path)
            .output()
            .unwrap();
        super::run::assert_success(&out);
        std::fs::read(path).unwrap()
    };
    let a = run("21", "a.json");
    assert_eq!(a, run("21", "b.json"));
    assert_ne!(a, run("22", "c.json"));
    let v: serde_json::Value = serde_json::from_slice(&a).unwrap();
    for key in ["seed", "home", "goal_class", "start_distance", "steps"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let step = &v["steps"][0];
    for key in [
        "pose",
        "action",
        "reward",
        "reward_parts",
        "collision",
        "distance",
        "success",
    ] {
        assert!(step.get(key).is_some(), "step misses {key}");
    }
    for key in ["collision", "step", "progress", "success"] {
        assert!(
            step["reward_parts"].get(key).is_some(),
            "reward_parts misses {key}"
        );
    }
}
