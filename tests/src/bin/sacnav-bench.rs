//! `sacnav-bench`: measures every hop of the pipeline in one run, beside the machine's own
//! memcpy bandwidth and a Unix-socket + serializer baseline, and prints a table and JSON.

use std::io::{BufReader, BufWriter, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use clap::{Parser, Subcommand};
use sacnav_collector::{SyntheticFrames, SyntheticSource};
use sacnav_replay::format::UnrollFlags;
use sacnav_replay::{CropBatch, CropSampler, OpenUnroll, ShardStore};
use sacnav_shared::{Config, FrameHeader, FrameLayout, SplitMix64, body_checksum};
use sacnav_tests::{Proc, bin, read_status, wait_for_status};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Throughput of each hop of the sacnav pipeline on the default frame layout, with the
/// machine's memcpy bandwidth and a socket + serializer baseline measured in the same run.
#[derive(Debug, Parser)]
#[command(name = "sacnav-bench", version, about, long_about)]
struct Args {
    #[command(subcommand)]
    worker: Option<Command>,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Frames each collector sends in the ingest runs.
    #[arg(long, default_value_t = 150_000)]
    frames: u64,
    /// Seconds of each sampling run.
    #[arg(long, default_value_t = 3.0)]
    sample_seconds: f64,
    /// Directory for the benchmark's run directories (default: a temporary one).
    #[arg(long)]
    dir: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// (internal) Sample crops from a store for a while and print JSON figures.
    SampleWorker {
        #[arg(long)]
        dir: PathBuf,
        #[arg(long)]
        batch: usize,
        #[arg(long)]
        crop_len: usize,
        #[arg(long)]
        seconds: f64,
    },
    /// (internal) Render the camera view for a while and print JSON figures.
    RenderWorker {
        #[arg(long)]
        seconds: f64,
        #[arg(long, default_value_t = 1)]
        tiles: u32,
    },
    /// Fill the store of a run directory with `frames` synthetic frames (for sampling runs).
    Fill {
        #[arg(long)]
        dir: PathBuf,
        #[arg(long)]
        frames: u64,
    },
    /// (internal) Receive serialized frames on a Unix socket and print JSON figures.
    SocketSink {
        #[arg(long)]
        socket: PathBuf,
        #[arg(long)]
        frames: u64,
    },
}

/// A frame as a serializer-based pipeline would ship it.
#[derive(Debug, Serialize, Deserialize)]
struct WireFrame {
    collector_id: u32,
    episode_id: u64,
    step: u32,
    flags: u16,
    goal_class: u32,
    action: [f32; 2],
    prev_action: [f32; 2],
    reward: f32,
    geodesic: f32,
    pose: [f32; 3],
    body_checksum: u64,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    mask: Vec<u8>,
    lidar: Vec<f32>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    match args.worker {
        Some(Command::SampleWorker {
            dir,
            batch,
            crop_len,
            seconds,
        }) => sample_worker(&dir, batch, crop_len, seconds),
        Some(Command::SocketSink { socket, frames }) => socket_sink(&socket, frames),
        Some(Command::Fill { dir, frames }) => fill_store(&dir, frames).map(|_| ()),
        Some(Command::RenderWorker { seconds, tiles }) => render_worker(seconds, tiles),
        None => run_all(&args),
    }
}

fn run_all(args: &Args) -> anyhow::Result<()> {
    let tmp = tempfile::tempdir()?;
    let base = args.dir.clone().unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&base)?;
    let result = measure_all(args, &base);
    // Shards live on /dev/shm: remove them whether or not the measurements succeeded.
    for entry in std::fs::read_dir(&base)?.flatten() {
        if entry.path().join("shards").exists() {
            let _ = Process::new(bin("sacnav-replay"))
                .args(["clean", "--dir"])
                .arg(entry.path())
                .status();
        }
    }
    result
}

fn measure_all(args: &Args, base: &Path) -> anyhow::Result<()> {
    let config = Config::load(None)?;
    let layout = config.layout.clone();
    let frame_bytes = layout.frame_bytes();
    eprintln!("frame layout: {layout}");

    // memcpy is measured at the start, in the middle and at the end; the ratios use the
    // median, so a shared machine's swings between phases count less.
    let capacity = config.replay.total_slots() as usize * frame_bytes;
    let mut memcpy_samples = vec![memcpy_gbps(frame_bytes, capacity)];
    eprintln!(
        "memcpy (frame-sized copies into {} MiB): {:.2} GB/s",
        capacity >> 20,
        memcpy_samples[0]
    );

    let mut ingest = Vec::new();
    let mut publish = Value::Null;
    for n in [1u32, 2, 4] {
        let r = ingest_run(&base.join(format!("ingest-{n}")), n, args.frames, None)?;
        eprintln!(
            "ingest, {n} collector(s): {:.0} frames/s, {:.2} GB/s, lost {}",
            r.frames_per_s, r.gbps, r.lost
        );
        if n == 1 {
            publish = json!({ "frames_per_s": r.publish_fps, "gbps": r.publish_fps * frame_bytes as f64 / 1e9 });
        }
        ingest.push(json!({ "collectors": n, "frames_per_s": r.frames_per_s, "gbps": r.gbps, "lost": r.lost, "invalid": r.invalid }));
    }
    let disk_dir = base.join("ingest-disk");
    let disk_cfg = disk_dir.with_extension("toml");
    std::fs::write(&disk_cfg, "[replay]\nstorage = \"dir\"\n")?;
    let disk = ingest_run(&disk_dir, 2, args.frames, Some(&disk_cfg))?;
    eprintln!(
        "ingest to the run directory's file system, 2 collectors: {:.2} GB/s",
        disk.gbps
    );

    memcpy_samples.push(memcpy_gbps(frame_bytes, capacity));
    // Sampling from another process: a small store (larger than the last-level cache, so the
    // comparison measures the sampler and not the cache), one 10× larger, and for reference
    // one that fits in the cache. Each is filled directly through the store's writer.
    let llc = last_level_cache_bytes().unwrap_or(32 << 20);
    let small_frames = (llc + llc / 4).div_ceil(frame_bytes as u64).max(2048);
    let large_frames = 10 * small_frames;
    let cached_frames = (llc / 4 / frame_bytes as u64).clamp(256, 2048);
    let (batch, crop_len) = (
        config.sampler.batch as usize,
        config.sampler.crop_len as usize,
    );
    let measure = |name: &str, frames: u64| -> anyhow::Result<Value> {
        let dir = fill_store(&base.join(name), frames)?;
        let v = run_sample_worker(&dir, batch, crop_len, args.sample_seconds)?;
        let _ = Process::new(bin("sacnav-replay"))
            .args(["clean", "--dir"])
            .arg(&dir)
            .status();
        Ok(v)
    };
    let s_cached = measure("sample-cached", cached_frames)?;
    let s_small = measure("sample-small", small_frames)?;
    let s_large = measure("sample-large", large_frames)?;
    // SAC updates of the learner's presets (B × T from the sampler config) on crops of a
    // filled store, sampled ahead on a thread: `small` (the CPU preset) and `paper` (the GPU
    // preset; on a CPU only a couple of its updates are timed, for scale).
    let learner_dir = fill_store(&base.join("learner"), small_frames)?;
    let learner_bench = |preset: &str, updates: usize| -> anyhow::Result<Value> {
        let mut cmd = Process::new(bin("sacnav-learner"));
        cmd.args(["bench", "--preset", preset, "--device", "auto", "--updates"])
            .arg(updates.to_string())
            .arg("--batch")
            .arg(batch.to_string())
            .arg("--crop-len")
            .arg(crop_len.to_string())
            .arg("--dir")
            .arg(&learner_dir);
        let mut p = Proc::spawn("learner", &mut cmd)?;
        let (status, out) = p
            .wait_timeout(Duration::from_secs(600))
            .context("learner bench hung")?;
        ensure!(status.success(), "learner bench ({preset}) failed: {out}");
        let line = out
            .lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .unwrap_or("{}");
        Ok(serde_json::from_str::<Value>(line)?)
    };
    let learner = learner_bench("small", 6);
    let learner_paper = match learner {
        Ok(_) => learner_bench("paper", 2),
        Err(_) => Ok(Value::Null),
    };
    let _ = Process::new(bin("sacnav-replay"))
        .args(["clean", "--dir"])
        .arg(&learner_dir)
        .status();
    let (learner, learner_paper) = (learner?, learner_paper?);
    eprintln!("learner, paper preset: {learner_paper}");
    eprintln!("learner: {learner}");
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let sample = json!({
        "batch": batch,
        "crop_len": crop_len,
        "crops_per_s": f(&s_large, "crops_per_s"),
        "gbps": f(&s_large, "gbps"),
        "ms_per_batch_small": f(&s_small, "ms_per_batch"),
        "ms_per_batch_large": f(&s_large, "ms_per_batch"),
        "frames_small": small_frames,
        "frames_large": large_frames,
        "last_level_cache_bytes": llc,
        "cached": { "frames": cached_frames, "ms_per_batch": f(&s_cached, "ms_per_batch"), "gbps": f(&s_cached, "gbps") },
        "torn_retries": f(&s_large, "torn") + f(&s_small, "torn"),
    });
    eprintln!("sampling: {sample}");

    let home = home_generation(&config.home);
    eprintln!("home generation: {home}");
    let render = render_throughput(base)?;
    eprintln!("render: {render}");
    let mut sim = sim_throughput(&config);
    sim["home_ms_per_floor"] = home["ms_per_floor"].clone();
    eprintln!("simulator: {sim}");
    let socket = socket_baseline(base, &layout, args.frames)?;
    eprintln!("socket + bincode baseline: {socket}");
    memcpy_samples.push(memcpy_gbps(frame_bytes, capacity));
    let mut sorted = memcpy_samples.clone();
    sorted.sort_by(f64::total_cmp);
    let memcpy = sorted[1];

    let best_ingest = ingest
        .iter()
        .filter(|r| r["collectors"].as_u64() >= Some(2))
        .map(|r| f(r, "gbps"))
        .fold(0.0, f64::max);
    let zero_copy_fps = f(&ingest[0], "frames_per_s");
    let lost: u64 = ingest
        .iter()
        .map(|r| r["lost"].as_u64().unwrap_or(u64::MAX))
        .sum();
    let ratios = json!({
        "ingest_vs_memcpy": best_ingest / memcpy,
        "sample_vs_memcpy": f(&sample, "gbps") / memcpy,
        "large_vs_small_ms_per_batch": f(&sample, "ms_per_batch_large") / f(&sample, "ms_per_batch_small"),
        "zero_copy_vs_socket_frames": zero_copy_fps / f(&socket, "frames_per_s"),
    });
    let targets = json!({
        "ingest_at_least_0_5_memcpy_no_loss": f(&ratios, "ingest_vs_memcpy") >= 0.5 && lost == 0,
        "sample_at_least_0_7_memcpy": f(&ratios, "sample_vs_memcpy") >= 0.7,
        "large_batch_within_1_25_small": f(&ratios, "large_vs_small_ms_per_batch") <= 1.25,
        "zero_copy_at_least_3x_socket": f(&ratios, "zero_copy_vs_socket_frames") >= 3.0,
        "render_at_least_1500_steps_one_core": f(&render["render"], "batched_steps_per_s_one_thread") >= 1500.0,
        "collector_at_least_1134_steps_one_core": f(&render["collector"], "steps_per_s") >= 1134.0,
        "learner_small_update_under_0_3_s": f(&learner, "ms_per_update") < 300.0,
        "learner_wait_under_5_percent": f(&learner, "wait_fraction") < 0.05,
    });
    let mut targets = targets;
    // The paper preset's goal is for a GPU: more experience steps consumed per second than
    // the paper's 8 GPUs (1,134/s). On a CPU the figure is reported, not judged.
    if learner_paper["device"]
        .as_str()
        .is_some_and(|d| d != "flex")
    {
        targets["learner_paper_over_1134_sampled_steps_per_s"] =
            json!(f(&learner_paper, "sampled_steps_per_s") > 1134.0);
    }
    let result = json!({
        "frame_bytes": frame_bytes,
        "layout": layout.describe(),
        "memcpy_gbps": memcpy,
        "memcpy_samples_gbps": memcpy_samples,
        "publish": publish,
        "ingest": ingest,
        "ingest_disk": { "collectors": 2, "frames_per_s": disk.frames_per_s, "gbps": disk.gbps, "lost": disk.lost },
        "sample": sample,
        "socket_baseline": socket,
        "home_generation": home,
        "sim": sim,
        "learner": learner,
        "learner_paper": learner_paper,
        "render": render["render"],
        "collector": render["collector"],
        "ratios": ratios,
        "targets_met": targets,
    });
    print_table(&result);
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&result)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn print_table(r: &Value) {
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    println!(
        "{:<44} {:>14} {:>10} {:>10}",
        "hop", "frames/s", "GB/s", "× memcpy"
    );
    let memcpy = f(&r["memcpy_gbps"]);
    let row = |name: &str, fps: f64, gbps: f64| {
        println!(
            "{name:<44} {fps:>14.0} {gbps:>10.2} {:>10.2}",
            gbps / memcpy
        );
    };
    row("memcpy, frame-sized copies", f64::NAN, memcpy);
    row(
        "collector publish (1 collector)",
        f(&r["publish"]["frames_per_s"]),
        f(&r["publish"]["gbps"]),
    );
    if let Some(list) = r["ingest"].as_array() {
        for i in list {
            row(
                &format!(
                    "replay ingest, {} collector(s), shm shards",
                    i["collectors"]
                ),
                f(&i["frames_per_s"]),
                f(&i["gbps"]),
            );
        }
    }
    row(
        "replay ingest, 2 collectors, run-dir shards",
        f(&r["ingest_disk"]["frames_per_s"]),
        f(&r["ingest_disk"]["gbps"]),
    );
    let s = &r["sample"];
    row(
        "sampler B=32 T=20 (crops/s), other process",
        f(&s["crops_per_s"]),
        f(&s["gbps"]),
    );
    row(
        "unix socket + bincode baseline",
        f(&r["socket_baseline"]["frames_per_s"]),
        f(&r["socket_baseline"]["gbps"]),
    );
    println!(
        "sampler ms/batch: {:.3} at {} frames, {:.3} at {} frames ({:.3} at {} frames, in cache)",
        f(&s["ms_per_batch_small"]),
        s["frames_small"],
        f(&s["ms_per_batch_large"]),
        s["frames_large"],
        f(&s["cached"]["ms_per_batch"]),
        s["cached"]["frames"]
    );
    println!(
        "home generation + navigation grid + one distance field: {:.1} ms per floor (worst {:.1})",
        f(&r["home_generation"]["ms_per_floor"]),
        f(&r["home_generation"]["worst_ms_per_floor"])
    );
    println!(
        "simulator (physics + LiDAR + reward, no images): {:.0} steps/s, {:.0} LiDAR scans/s",
        f(&r["sim"]["steps_per_s"]),
        f(&r["sim"]["lidar_scans_per_s"])
    );
    println!(
        "render 64x64 RGB+depth+mask ({}): single views {:.0} steps/s on one lavapipe thread, {:.0} on all; tiled 16 to a target {:.0} steps/s on one thread",
        r["render"]["adapter"],
        f(&r["render"]["steps_per_s_one_thread"]),
        f(&r["render"]["steps_per_s"]),
        f(&r["render"]["batched_steps_per_s_one_thread"]),
    );
    println!(
        "full sim collector step (physics, LiDAR, render, publish), one lavapipe thread: {:.0} steps/s with {} environments batched, {:.0} with one",
        f(&r["collector"]["steps_per_s"]),
        r["collector"]["envs"],
        f(&r["collector"]["single_env_steps_per_s"]),
    );
    println!(
        "learner, small preset, B={} T={} on {}: {:.0} ms per SAC update, {:.2} updates/s, {:.0} sampled steps/s, waiting for batches {:.1} % of the time",
        r["learner"]["batch"],
        r["learner"]["crop_len"],
        r["learner"]["device"],
        f(&r["learner"]["ms_per_update"]),
        f(&r["learner"]["updates_per_s"]),
        f(&r["learner"]["sampled_steps_per_s"]),
        100.0 * f(&r["learner"]["wait_fraction"]),
    );
    println!(
        "learner, paper preset, B={} T={} on {}: {:.0} ms per SAC update, {:.0} sampled steps/s",
        r["learner_paper"]["batch"],
        r["learner_paper"]["crop_len"],
        r["learner_paper"]["device"],
        f(&r["learner_paper"]["ms_per_update"]),
        f(&r["learner_paper"]["sampled_steps_per_s"]),
    );
    println!("ratios: {}", r["ratios"]);
    println!("targets met: {}", r["targets_met"]);
}

/// Environments a collector steps together in the batched collector measurement (`--envs`).
const COLLECTOR_BATCH: u32 = 16;

/// Renders per second (RGB + depth + mask at the default 64×64, read back into a frame) in a
/// separate process, with lavapipe on one thread and on all; and the full simulated collector
/// step (physics, LiDAR, render, publish) against a replay.
fn render_throughput(base: &Path) -> anyhow::Result<Value> {
    let exe = std::env::current_exe()?;
    let run = |threads: Option<&str>, tiles: u32| -> anyhow::Result<Value> {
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
        let mut p = Proc::spawn("render", &mut cmd)?;
        let (status, out) = p
            .wait_timeout(Duration::from_secs(120))
            .context("render worker hung")?;
        ensure!(status.success(), "render worker failed: {out}");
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
    let pinned = std::thread::available_parallelism().is_ok_and(|n| n.get() > 1)
        && Process::new("taskset")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success());
    let mut replay_cmd = if pinned {
        let mut c = Process::new("taskset");
        c.args(["-c", "1-1023"]).arg(bin("sacnav-replay"));
        c
    } else {
        Process::new(bin("sacnav-replay"))
    };
    let mut replay = Proc::spawn("replay", replay_cmd.args(["run", "--dir"]).arg(&dir))?;
    wait_for_status(&dir, Duration::from_secs(60), |_| true).context("replay did not start")?;
    let collector_fps = |envs: u32| -> anyhow::Result<f64> {
        let mut c = if pinned {
            let mut c = Process::new("taskset");
            c.args(["-c", "0"]).arg(bin("sacnav-collector"));
            c
        } else {
            Process::new(bin("sacnav-collector"))
        };
        c.args(["--source", "sim", "--id", "100", "--envs"])
            .arg(envs.to_string())
            .arg("--frames")
            .arg((6000 / envs).to_string())
            .arg("--dir")
            .arg(&dir)
            .env("LP_NUM_THREADS", "1");
        let mut p = Proc::spawn("collector", &mut c)?;
        let (status, out) = p
            .wait_timeout(Duration::from_secs(300))
            .context("collector hung")?;
        ensure!(status.success(), "sim collector failed: {out}");
        let v: Value = serde_json::from_str(out.trim())?;
        Ok(v["frames_per_s"].as_f64().unwrap_or(0.0))
    };
    let single = collector_fps(1)?;
    let batched = collector_fps(COLLECTOR_BATCH)?;
    replay.stop(Duration::from_secs(20));
    Ok(json!({
        "render": {
            "adapter": one["adapter"],
            "width": one["width"],
            "height": one["height"],
            "steps_per_s_one_thread": one["renders_per_s"],
            "steps_per_s": all["renders_per_s"],
            "tiled_16_views_per_s_one_thread": tiled["renders_per_s"],
            "batched_steps_per_s_one_thread": tiled["renders_per_s"],
        },
        "collector": {
            "steps_per_s": batched,
            "envs": COLLECTOR_BATCH,
            "single_env_steps_per_s": single,
            "lavapipe_threads": 1,
            "pinned_to_one_core": pinned,
        },
    }))
}

fn render_worker(seconds: f64, tiles: u32) -> anyhow::Result<()> {
    use sacnav_collector::render::{Renderer, View};
    use sacnav_collector::sim::{Env, EpisodeMode};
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
                    pose: sacnav_collector::sim::Pose2 {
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
    println!(
        "{}",
        json!({ "renders_per_s": n as f64 / t0.elapsed().as_secs_f64(), "adapter": renderer.adapter_name(), "width": w, "height": h })
    );
    Ok(())
}

/// Simulator steps per second on one core (physics, LiDAR, reward and success; no images),
/// with a random policy over episodes in training homes, and LiDAR scans per second.
fn sim_throughput(config: &Config) -> Value {
    use sacnav_collector::sim::{Env, EpisodeMode, Policy, RandomPolicy};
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
    let mut out = vec![[0.0f32; 3]; sacnav_shared::LIDAR_RAYS];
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
    json!({
        "steps_per_s": steps_per_s,
        "episodes": resets,
        "lidar_scans_per_s": f64::from(scans) / start.elapsed().as_secs_f64(),
        "lidar_rays": sacnav_shared::LIDAR_RAYS,
        "images": false,
    })
}

/// Milliseconds per floor to generate homes, build their navigation grid and one distance
/// field, over the first 40 training seeds.
fn home_generation(config: &sacnav_shared::HomeConfig) -> Value {
    use sacnav_collector::home::{FloorNav, generate_home};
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
    json!({
        "floors": floors,
        "ms_per_floor": start.elapsed().as_secs_f64() * 1e3 / f64::from(floors.max(1)),
        "worst_ms_per_floor": worst,
    })
}

/// Size of the last-level cache, from sysfs.
fn last_level_cache_bytes() -> Option<u64> {
    let base = Path::new("/sys/devices/system/cpu/cpu0/cache");
    let mut best = None;
    for entry in std::fs::read_dir(base).ok()?.flatten() {
        let Ok(text) = std::fs::read_to_string(entry.path().join("size")) else {
            continue;
        };
        let text = text.trim();
        let (num, mult) = match text.strip_suffix('K') {
            Some(n) => (n, 1u64 << 10),
            None => match text.strip_suffix('M') {
                Some(n) => (n, 1 << 20),
                None => (text, 1),
            },
        };
        let Ok(n) = num.parse::<u64>() else { continue };
        let bytes = n * mult;
        best = best.max(Some(bytes));
    }
    best
}

/// GB/s of frame-sized copies from a small, cache-resident ring (like a collector's sample
/// pool) into a destination as large as the replay's shards: the copy the replay makes.
fn memcpy_gbps(frame_bytes: usize, capacity: usize) -> f64 {
    let src = vec![0x5Au8; 4 << 20];
    let mut dst = vec![0u8; capacity];
    let nsrc = src.len() / frame_bytes;
    let ndst = capacity / frame_bytes;
    let mut best: f64 = 0.0;
    for _pass in 0..4 {
        let start = Instant::now();
        for i in 0..ndst {
            let s = (i % nsrc) * frame_bytes;
            let d = i * frame_bytes;
            dst[d..d + frame_bytes].copy_from_slice(&src[s..s + frame_bytes]);
        }
        std::hint::black_box(&mut dst);
        best = best.max((ndst * frame_bytes) as f64 / start.elapsed().as_secs_f64() / 1e9);
    }
    best
}

struct IngestResult {
    frames_per_s: f64,
    gbps: f64,
    publish_fps: f64,
    lost: u64,
    invalid: u64,
}

/// Runs a replay and `n` collectors sending `frames` each as fast as they can.
fn ingest_run(
    dir: &Path,
    n: u32,
    frames: u64,
    config: Option<&Path>,
) -> anyhow::Result<IngestResult> {
    let _ = Process::new(bin("sacnav-replay"))
        .args(["clean", "--dir"])
        .arg(dir)
        .status();
    std::fs::create_dir_all(dir)?;
    let mut cmd = Process::new(bin("sacnav-replay"));
    cmd.args(["run", "--dir"]).arg(dir);
    if let Some(c) = config {
        cmd.arg("--config").arg(c);
    }
    let mut replay = Proc::spawn("replay", &mut cmd)?;
    wait_for_status(dir, Duration::from_secs(60), |_| true).context("replay did not start")?;
    let mut collectors = Vec::new();
    for id in 0..n {
        let mut c = Process::new(bin("sacnav-collector"));
        c.arg("--dir")
            .arg(dir)
            .args(["--id", &id.to_string(), "--frames", &frames.to_string()]);
        if let Some(cfg) = config {
            c.arg("--config").arg(cfg);
        }
        collectors.push(Proc::spawn("collector", &mut c)?);
    }
    let mut sent = 0;
    let mut publish_fps = 0.0;
    for c in &mut collectors {
        let (status, out) = c
            .wait_timeout(Duration::from_secs(600))
            .context("collector hung")?;
        ensure!(status.success(), "collector failed: {out}");
        let v: Value = serde_json::from_str(out.trim())?;
        sent += v["frames"].as_u64().unwrap_or(0);
        publish_fps += v["frames_per_s"].as_f64().unwrap_or(0.0);
    }
    let status = wait_for_status(dir, Duration::from_secs(30), |s| {
        s["frames"].as_u64() >= Some(sent)
    })
    .or_else(|| read_status(dir))
    .context("no replay status")?;
    replay.stop(Duration::from_secs(20));
    let stored = status["frames"].as_u64().unwrap_or(0);
    let secs = (status["last_frame_unix_ns"].as_u64().unwrap_or(0) as f64
        - status["first_frame_unix_ns"].as_u64().unwrap_or(0) as f64)
        / 1e9;
    if secs <= 0.0 {
        bail!("replay stored no frames in {}", dir.display());
    }
    Ok(IngestResult {
        frames_per_s: stored as f64 / secs,
        gbps: status["bytes"].as_f64().unwrap_or(0.0) / secs / 1e9,
        publish_fps: publish_fps / f64::from(n),
        lost: sent.saturating_sub(stored),
        invalid: status["invalid"].as_u64().unwrap_or(0),
    })
}

/// Fills a store of exactly `frames` slots with synthetic unrolls of 20..=100 steps.
fn fill_store(dir: &Path, frames: u64) -> anyhow::Result<PathBuf> {
    let _ = Process::new(bin("sacnav-replay"))
        .args(["clean", "--dir"])
        .arg(dir)
        .status();
    std::fs::create_dir_all(dir)?;
    let base = Config::load(None)?;
    let mib = (frames * base.layout.frame_bytes() as u64).div_ceil(1 << 20) + 1;
    let text = format!("[replay]\nshard_count = 1\ncapacity_mib = {mib}\nmax_collectors = 1\n");
    let config = Config::from_toml(&text, "bench")?;
    let (mut store, _) = ShardStore::open(dir, &config)?;
    let layout = config.layout.clone();
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let mut rng = SplitMix64::new(1);
    let mut episode = 0;
    let synth = SyntheticFrames::new(&layout);
    while store.counters().live_frames + 100 <= store.total_slots()
        && store.counters().evicted_unrolls == 0
    {
        let len = 20 + rng.below(81) as u32;
        let mut unroll = OpenUnroll::new(0, episode, 0);
        for step in 0..len {
            let mut h = FrameHeader::default();
            synth.write(0, episode, step, len, &mut h, body);
            store.push_frame(&mut unroll, &h, body)?;
        }
        store.commit(unroll, UnrollFlags::EPISODE_END);
        episode += 1;
    }
    Ok(dir.to_path_buf())
}

fn run_sample_worker(
    dir: &Path,
    batch: usize,
    crop_len: usize,
    seconds: f64,
) -> anyhow::Result<Value> {
    let exe = std::env::current_exe()?;
    let mut cmd = Process::new(exe);
    cmd.args(["sample-worker", "--dir"]).arg(dir).args([
        "--batch",
        &batch.to_string(),
        "--crop-len",
        &crop_len.to_string(),
        "--seconds",
        &seconds.to_string(),
    ]);
    let mut p = Proc::spawn("sampler", &mut cmd)?;
    let (status, out) = p
        .wait_timeout(Duration::from_secs_f64(seconds + 120.0))
        .context("sampler hung")?;
    ensure!(status.success(), "sampler failed: {out}");
    Ok(serde_json::from_str(out.trim())?)
}

fn sample_worker(dir: &Path, batch: usize, crop_len: usize, seconds: f64) -> anyhow::Result<()> {
    let mut sampler = CropSampler::open(dir, None, 7)?;
    let layout = sampler.layout().clone();
    let mut b = CropBatch::new(&layout, batch, crop_len);
    for _ in 0..5 {
        sampler.sample(&mut b)?;
    }
    let start = Instant::now();
    let mut batches = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        sampler.sample(&mut b)?;
        batches += 1;
    }
    let secs = start.elapsed().as_secs_f64();
    let crops = batches * batch as u64;
    let bytes = crops as f64 * crop_len as f64 * b.bytes_per_step() as f64;
    println!(
        "{}",
        json!({
            "batches": batches,
            "crops_per_s": crops as f64 / secs,
            "gbps": bytes / secs / 1e9,
            "ms_per_batch": secs * 1e3 / batches as f64,
            "torn": sampler.stats().torn,
            "live_frames": sampler.counters().live_frames,
        })
    );
    Ok(())
}

/// The same synthetic frames, serialized with bincode and sent over a Unix domain socket to
/// a process that deserializes and checks each one.
fn socket_baseline(base: &Path, layout: &FrameLayout, frames: u64) -> anyhow::Result<Value> {
    let path = base.join("baseline.sock");
    let _ = std::fs::remove_file(&path);
    let exe = std::env::current_exe()?;
    let mut cmd = Process::new(exe);
    cmd.args(["socket-sink", "--socket"])
        .arg(&path)
        .args(["--frames", &frames.to_string()]);
    let mut sink = Proc::spawn("socket-sink", &mut cmd)?;
    let deadline = Instant::now() + Duration::from_secs(10);
    let stream = loop {
        match UnixStream::connect(&path) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => return Err(e.into()),
        }
    };
    let mut out = BufWriter::with_capacity(1 << 20, stream);
    let mut source = SyntheticSource::new(layout, 0, 1, (5, 250));
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let mut h = FrameHeader::default();
    for _ in 0..frames {
        source.advance();
        source.write(&mut h, body);
        let v = layout.body(body);
        let wire = WireFrame {
            collector_id: h.collector_id,
            episode_id: h.episode_id,
            step: h.step,
            flags: h.flags,
            goal_class: h.goal_class,
            action: h.action,
            prev_action: h.prev_action,
            reward: h.reward,
            geodesic: h.geodesic,
            pose: h.pose,
            body_checksum: h.body_checksum,
            rgb: v.rgb().unwrap_or_default().to_vec(),
            depth: v.depth().unwrap_or_default().to_vec(),
            mask: v.mask().unwrap_or_default().to_vec(),
            lidar: v
                .lidar()
                .unwrap_or_default()
                .iter()
                .flatten()
                .copied()
                .collect(),
        };
        let bytes = bincode::serialize(&wire)?;
        out.write_all(&(bytes.len() as u64).to_le_bytes())?;
        out.write_all(&bytes)?;
    }
    out.flush()?;
    drop(out);
    let (status, text) = sink
        .wait_timeout(Duration::from_secs(600))
        .context("socket sink hung")?;
    ensure!(status.success(), "socket sink failed: {text}");
    let v: Value = serde_json::from_str(text.trim())?;
    Ok(json!({
        "frames_per_s": v["frames_per_s"],
        "gbps": v["frames_per_s"].as_f64().unwrap_or(0.0) * layout.frame_bytes() as f64 / 1e9,
        "serializer": "bincode 1 (serde)",
    }))
}

fn socket_sink(path: &Path, frames: u64) -> anyhow::Result<()> {
    let listener = UnixListener::bind(path)?;
    let (stream, _) = listener.accept()?;
    let mut input = BufReader::with_capacity(1 << 20, stream);
    let layout = Config::load(None)?.layout;
    let mut buf = Vec::new();
    let mut rebuilt = vec![0u64; layout.body_bytes() / 8];
    let mut start = None;
    let mut ok = 0u64;
    for _ in 0..frames {
        let mut len = [0u8; 8];
        input.read_exact(&mut len)?;
        buf.resize(u64::from_le_bytes(len) as usize, 0);
        input.read_exact(&mut buf)?;
        start.get_or_insert_with(Instant::now);
        let wire: WireFrame = bincode::deserialize(&buf)?;
        // Check it as the replay checks a frame: rebuild the body, compare its checksum.
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut rebuilt);
        let mut views = layout.body_mut(body);
        if let Some(d) = views.rgb_mut() {
            d.copy_from_slice(&wire.rgb);
        }
        if let Some(d) = views.depth_mut() {
            d.copy_from_slice(&wire.depth);
        }
        if let Some(d) = views.mask_mut() {
            d.copy_from_slice(&wire.mask);
        }
        if let Some(d) = views.lidar_mut() {
            bytemuck::cast_slice_mut::<[f32; 3], f32>(d).copy_from_slice(&wire.lidar);
        }
        if body_checksum(body) == wire.body_checksum {
            ok += 1;
        }
    }
    let secs = start.map_or(0.0, |s| s.elapsed().as_secs_f64());
    ensure!(
        ok == frames,
        "{} of {frames} frames arrived corrupted",
        frames - ok
    );
    println!(
        "{}",
        json!({ "frames": frames, "frames_per_s": frames as f64 / secs.max(1e-9) })
    );
    Ok(())
}
