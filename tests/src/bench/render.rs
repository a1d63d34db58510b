//! The camera renderer in a worker process, and the full simulated collector step against a
//! replay.

use std::path::Path;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use anyhow::{Context, ensure};
use sacnav_shared::Config;
use sacnav_sim::render::{Renderer, View};
use sacnav_sim::{Env, EpisodeMode, Pose2};

use super::report::{
    CollectorFigures, CollectorLearnedFigures, RenderFigures, RenderWorkerFigures,
};
use super::sim_collector::{can_pin, on_cores, sim_collector_run};
use crate::{Proc, bin, wait_for_status};

/// Environments a collector steps together in the batched collector measurement (`--envs`).
pub(super) const COLLECTOR_BATCH: u32 = 16;

/// The collector figures of one bench run: the random policy, and the learned one with the
/// `small` and the `paper` network.
#[derive(Debug)]
pub struct CollectorRuns {
    /// The random policy.
    pub random: CollectorFigures,
    /// The learned policy, `small` preset.
    pub learned: CollectorLearnedFigures,
    /// The learned policy, `paper` preset.
    pub learned_paper: CollectorLearnedFigures,
}

/// Renders per second (RGB + depth + mask at the default 64×64, read back into a frame) in a
/// separate process, with lavapipe on one thread and on all; and the full simulated collector
/// step (physics, LiDAR, render, publish) against a replay.
pub fn render_throughput(base: &Path) -> anyhow::Result<(RenderFigures, CollectorRuns)> {
    let exe = std::env::current_exe()?;
    let run = |threads: Option<&str>, tiles: u32| -> anyhow::Result<RenderWorkerFigures> {
        let mut cmd = Process::new(&exe);
        cmd.args([
            "render-worker",
            "--seconds",
            "2",
            "--tiles",
            &tiles.to_string(),
        ]);
        if let Some(t) = threads {
            cmd.env("LP_NUM_THREADS", t);
        }
        let out = Proc::spawn("render worker", &mut cmd)?.wait_success(Duration::from_secs(120))?;
        Ok(serde_json::from_str(out.trim())?)
    };
    let one = run(Some("1"), 1)?;
    let all = run(None, 1)?;
    let tiled = run(Some("1"), 16)?;
    // The full collector step: a simulated collector with its camera, publishing to a replay.
    let dir = base.join("collector-sim");
    std::fs::create_dir_all(&dir)?;
    // Steps of every environment per second, over 6,000 frames, start-up included, with the
    // collector pinned to core 0 (its lavapipe thread too) and the replay kept off it, where
    // `taskset` exists and there is more than one core.
    let pinned = can_pin();
    let mut replay_cmd = on_cores(pinned, "1-1023", &bin("sacnav-replay"));
    let mut replay = Proc::spawn("replay", replay_cmd.args(["run", "--dir"]).arg(&dir))?;
    wait_for_status(&dir, Duration::from_secs(60), |_| true).context("replay did not start")?;
    let collector_fps = |envs: u32, policy: &str, config: Option<&Path>| {
        sim_collector_run(&dir, envs, policy, config, pinned)
    };
    let single = collector_fps(1, "random", None)?.frames_per_s;
    let batched = collector_fps(COLLECTOR_BATCH, "random", None)?.frames_per_s;
    // The learned policy: an untrained network of each preset, served as the learner would
    // serve its weights. The frame layout is the same for both, so one replay takes them.
    let learned = |preset: &str| -> anyhow::Result<CollectorLearnedFigures> {
        let config = dir.join(format!("{preset}.toml"));
        std::fs::write(&config, format!("[learner]\npreset = \"{preset}\"\n"))?;
        let mut server = Proc::spawn(
            "policy server",
            Process::new(bin("sacnav-learner"))
                .args(["publish", "--dir"])
                .arg(&dir)
                .arg("--config")
                .arg(&config),
        )?;
        let out = collector_fps(COLLECTOR_BATCH, "learned", Some(&config));
        server.stop(Duration::from_secs(10));
        let out = out?;
        ensure!(
            !out.policy_versions.is_empty() && out.policy_versions.iter().all(|&v| v == 1),
            "the learned collector ({preset} preset) did not act with the served weights: versions {:?}",
            out.policy_versions
        );
        Ok(CollectorLearnedFigures {
            preset: preset.to_owned(),
            steps_per_s: out.frames_per_s,
            envs: COLLECTOR_BATCH,
            vs_random: out.frames_per_s / batched,
            pinned_to_one_core: pinned,
        })
    };
    let learned_small = learned("small")?;
    let learned_paper = learned("paper")?;
    replay.stop(Duration::from_secs(20));
    let render = RenderFigures {
        adapter: one.adapter.clone(),
        width: one.width,
        height: one.height,
        steps_per_s_one_thread: one.renders_per_s,
        steps_per_s: all.renders_per_s,
        tiled_16_views_per_s_one_thread: tiled.renders_per_s,
        batched_steps_per_s_one_thread: tiled.renders_per_s,
    };
    let collector = CollectorFigures {
        steps_per_s: batched,
        envs: COLLECTOR_BATCH,
        single_env_steps_per_s: single,
        lavapipe_threads: 1,
        pinned_to_one_core: pinned,
    };
    Ok((
        render,
        CollectorRuns {
            random: collector,
            learned: learned_small,
            learned_paper,
        },
    ))
}

/// The worker: renders `tiles` views at a time into frames for `seconds`.
pub fn render_worker(seconds: f64, tiles: u32) -> anyhow::Result<RenderWorkerFigures> {
    let config = Config::load(None)?;
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let start = env.reset(1)?;
    let (w, h) = layout.image_size();
    let mut renderer = Renderer::tiled(w as u32, h as u32, tiles)?;
    if let Some((floor, _)) = env.floor_and_world() {
        renderer.set_floor(floor);
    }
    let tiles = renderer.tiles();
    let mut storages: Vec<Vec<u64>> = (0..tiles)
        .map(|_| vec![0u64; layout.body_bytes() / 8])
        .collect();
    let mut pose = start.pose;
    let t0 = Instant::now();
    let mut n = 0u64;
    while t0.elapsed().as_secs_f64() < seconds {
        let views: Vec<View> = (0..tiles)
            .map(|k| {
                pose.yaw += 0.05;
                View {
                    pose: Pose2 {
                        yaw: pose.yaw + k as f32 * 0.3,
                        ..pose
                    },
                    goal_class: start.goal_class,
                    slot: 0,
                }
            })
            .collect();
        let mut bodies: Vec<&mut [u8]> = storages
            .iter_mut()
            .map(|s| bytemuck::cast_slice_mut::<u64, u8>(s))
            .collect();
        renderer.render_batch(&views, &layout, &mut bodies)?;
        n += tiles as u64;
    }
    Ok(RenderWorkerFigures {
        renders_per_s: n as f64 / t0.elapsed().as_secs_f64(),
        adapter: renderer.adapter_name().to_string(),
        width: w,
        height: h,
    })
}
