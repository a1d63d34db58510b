//! The simulator without images, and home generation.

use std::time::Instant;

use sacnav_shared::{Config, HomeConfig, LIDAR_RAYS};
use sacnav_sim::home::{FloorNav, generate_home};
use sacnav_sim::{Env, EpisodeMode, Policy, RandomPolicy};

use super::report::{HomeFigures, SimFigures};

/// Simulator steps per second on one core (physics, LiDAR, reward and success; no images),
/// with a random policy over episodes in training homes, and LiDAR scans per second.
pub fn sim_throughput(config: &Config, home: &HomeFigures) -> SimFigures {
    let mut env = Env::new(config, EpisodeMode::Collect);
    let mut policy = RandomPolicy::new(1, &config.sim);
    let mut seed = 0;
    // Warm the home cache, as a long-running collector has it.
    for s in 0..8 {
        let _ = env.reset(s);
    }
    let steps = 30_000u32;
    let start = Instant::now();
    let mut resets = 0;
    for _ in 0..steps {
        if !env.running() {
            let _ = env.reset(seed % 8);
            seed += 1;
            resets += 1;
        }
        let Some(obs) = env.observation() else { break };
        let action = policy.act(obs);
        env.step(action);
    }
    let steps_per_s = f64::from(steps) / start.elapsed().as_secs_f64();
    let mut scans = 0u32;
    let mut out = vec![[0.0f32; 3]; LIDAR_RAYS];
    let start = Instant::now();
    if let Some((_, world)) = env.floor_and_world() {
        let pose = env.observation().map(|o| o.pose);
        if let Some(pose) = pose {
            while start.elapsed().as_secs_f64() < 1.0 {
                world.lidar(pose, &mut out);
                scans += 1;
            }
        }
    }
    SimFigures {
        steps_per_s,
        episodes: resets,
        lidar_scans_per_s: f64::from(scans) / start.elapsed().as_secs_f64(),
        lidar_rays: LIDAR_RAYS,
        images: false,
        home_ms_per_floor: home.ms_per_floor,
    }
}

/// Milliseconds per floor to generate homes, build their navigation grid and one distance
/// field, over the first 40 training seeds.
pub fn home_generation(config: &HomeConfig) -> HomeFigures {
    let start = Instant::now();
    let mut floors = 0u32;
    let mut worst: f64 = 0.0;
    for seed in 0..40 {
        let t = Instant::now();
        let home = generate_home(seed, config);
        for floor in &home.floors {
            let nav = FloorNav::new(floor);
            if let Some(&class) = floor.goal_classes().first() {
                std::hint::black_box(nav.field(floor, class));
            }
            floors += 1;
        }
        worst = worst.max(t.elapsed().as_secs_f64() * 1e3 / home.floors.len().max(1) as f64);
    }
    HomeFigures {
        floors,
        ms_per_floor: start.elapsed().as_secs_f64() * 1e3 / f64::from(floors.max(1)),
        worst_ms_per_floor: worst,
    }
}
