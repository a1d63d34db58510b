//! `sacnav-collector`: one collector process.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::{Parser, Subcommand, ValueEnum};
use sacnav_collector::home::{generate_home, write_home_png};
use sacnav_collector::sim::{Env, EpisodeMode, Policy, RandomPolicy, RoombaPolicy};
use sacnav_collector::{
    FramePublisher, FrameSample, FrameSource, PolicyKind, SimBatch, SyntheticSource,
};
use sacnav_shared::{CollisionMode, Config, FrameHeader, GOAL_CLASSES, RunIpc};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Source {
    /// Deterministic frames derived from (collector id, episode, step), valid checksums,
    /// random episode lengths (`[collector]` episode_len_min..=episode_len_max).
    Synthetic,
    /// The simulator: episodes in generated training homes, driven by `--policy`, with the
    /// camera's RGB, depth and goal mask rendered into each frame (unless `--no-camera`).
    Sim,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PolicyArg {
    /// Uniformly random twists within the limits.
    Random,
    /// Straight until a collision, then turn a random way until free.
    Roomba,
    /// The learner's newest published actor, loaded at episode starts (random twists until
    /// the first weights arrive).
    Learned,
}

impl From<PolicyArg> for PolicyKind {
    fn from(p: PolicyArg) -> Self {
        match p {
            PolicyArg::Random => PolicyKind::Random,
            PolicyArg::Roomba => PolicyKind::Roomba,
            PolicyArg::Learned => PolicyKind::Learned,
        }
    }
}

/// Produces one frame per environment step and publishes it, zero-copy, to the run's replay.
///
/// The collector writes each frame in place into a loaned iceoryx2 sample. No frame is dropped:
/// while no replay is attached it waits; a replay whose queue stays full past
/// `collector.send_timeout_ms` is presumed dead, its resources are cleaned, and the frame goes
/// to the next replay that attaches. SIGINT/SIGTERM stop it cleanly after the current frame.
#[derive(Debug, Parser)]
#[command(
    name = "sacnav-collector",
    version,
    about,
    long_about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: Args,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate home `--seed` and draw it top-down into a PNG (rooms coloured by type, walls
    /// black, narrow doors red, goal objects labelled; `*` marks a misplaced one). Prints a
    /// JSON summary.
    Home {
        /// Home seed (train below 1000000, validation below 1100000, test above).
        #[arg(long)]
        seed: u64,
        /// Output PNG file.
        #[arg(long)]
        png: PathBuf,
        /// Config file (TOML) with a `[home]` table.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Evaluate a policy on a fixed, seeded episode set of a split: success rate, SPL, soft
    /// SPL, collisions, by goal class and start distance. Prints a Markdown table; writes JSON
    /// (`--json`) and pictures with an index page (`--out`).
    Eval(EvalArgs),
    /// Render what the robot sees: run episode `--seed` with the Roomba policy and write the
    /// RGB, depth and goal-mask images of a few of its poses (`view-NN-rgb.png`, `-depth.png`,
    /// `-mask.png`) and a top-down picture of the floor with the path (`path.png`).
    View {
        /// Episode seed.
        #[arg(long)]
        seed: u64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Poses written.
        #[arg(long, default_value_t = 4)]
        poses: usize,
        /// Steps between them.
        #[arg(long, default_value_t = 12)]
        every: usize,
        /// Config file (TOML).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Run one episode (seeded by `--seed`) with a seeded policy and write the trajectory as
    /// JSON: `{"seed", "home", "floor", "goal_class", "start_distance", "steps": [{"pose",
    /// "action", "reward", "reward_parts", "collision", "distance", "success"}]}`. The same seed
    /// gives byte-identical output.
    Rollout {
        /// Episode seed.
        #[arg(long)]
        seed: u64,
        /// Most steps (the episode may end earlier on success).
        #[arg(long, default_value_t = 100)]
        steps: u32,
        /// Output JSON file.
        #[arg(long)]
        json: PathBuf,
        /// Policy.
        #[arg(long, value_enum, default_value = "random")]
        policy: PolicyArg,
        /// Config file (TOML).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// Running a collector.
#[derive(Debug, clap::Args)]
struct Args {
    /// Run directory shared with the replay (isolates this run's shared memory).
    #[arg(long, required = true)]
    dir: Option<PathBuf>,
    /// Where frames come from.
    #[arg(long, value_enum, default_value = "synthetic")]
    source: Source,
    /// Policy of the `sim` source.
    #[arg(long, value_enum, default_value = "random")]
    policy: PolicyArg,
    /// With the `sim` source: leave the camera off (image fields stay zero, success is decided
    /// geometrically). By default frames carry rendered RGB, depth and goal mask.
    #[arg(long)]
    no_camera: bool,
    /// With the `sim` source: environments stepped together by this process, their views
    /// rendered in one pass (faster per step on lavapipe). Environment k publishes as
    /// collector `--id` + k, so give collectors ids at least this far apart.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    envs: u32,
    /// Collector id (names its service; each live collector needs its own; with `--envs E`
    /// this process uses ids `--id` .. `--id` + E − 1).
    #[arg(long, default_value_t = 0)]
    id: u32,
    /// Config file (TOML); defaults apply to everything it leaves out.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Steps per second (0: as fast as possible).
    #[arg(long, default_value_t = 0.0)]
    rate: f64,
    /// Stop after this many steps (0: no limit); each step publishes one frame per environment.
    #[arg(long, default_value_t = 0)]
    frames: u64,
    /// Stop after this many seconds (0: no limit).
    #[arg(long, default_value_t = 0.0)]
    seconds: f64,
    /// Id of the first episode (default: from the clock, so a restarted collector never
    /// repeats an episode id).
    #[arg(long)]
    first_episode: Option<u64>,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Home { seed, png, config }) => home(seed, &png, config.as_deref()),
        Some(Command::Rollout {
            seed,
            steps,
            json,
            policy,
            config,
        }) => rollout(seed, steps, &json, policy, config.as_deref()),
        Some(Command::Eval(args)) => eval(args),
        Some(Command::View {
            seed,
            out,
            poses,
            every,
            config,
        }) => view(seed, &out, poses, every, config.as_deref()),
        None => collect(cli.run),
    }
}

fn home(seed: u64, png: &std::path::Path, config: Option<&std::path::Path>) -> anyhow::Result<()> {
    let config = Config::load(config)?;
    let start = Instant::now();
    let home = generate_home(seed, &config.home);
    let generated = start.elapsed();
    write_home_png(&home, png)?;
    let floors: Vec<_> = home
        .floors
        .iter()
        .map(|f| {
            serde_json::json!({
                "index": f.index,
                "area_m2": f.footprint.area(),
                "rooms": f.rooms.iter().map(|r| r.kind.name()).collect::<Vec<_>>(),
                "doors": f.doors.len(),
                "narrow_doors": f.doors.iter().filter(|d| d.narrow).count(),
                "objects": f.objects.len(),
                "goal_classes": f.goal_classes().iter().map(|&c| GOAL_CLASSES[c as usize]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let summary = serde_json::json!({
        "seed": seed,
        "split": home.split,
        "floors": floors,
        "generate_ms": generated.as_secs_f64() * 1e3,
        "png": png.display().to_string(),
    });
    println!("{summary}");
    Ok(())
}

fn view(
    seed: u64,
    out: &std::path::Path,
    poses: usize,
    every: usize,
    config: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    use sacnav_collector::eval::{EpisodeResult, EpisodeSpec, write_episode_png};
    use sacnav_collector::render::{write_depth_png, write_mask_png, write_rgb_png};
    let config = Config::load(config)?;
    let layout = config.layout.clone();
    if layout.range(sacnav_shared::Modality::Rgb).is_none() {
        bail!("the configured layout has no RGB image to view");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut env = Env::new(&config, EpisodeMode::Eval);
    env.enable_camera()?;
    let start = env.reset(seed)?;
    let mut policy = RoombaPolicy::new(seed, &config.sim);
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let (w, h) = layout.image_size();
    let mut path = vec![[start.pose.x, start.pose.y]];
    let mut collided = Vec::new();
    let mut written = 0;
    let mut header = sacnav_shared::FrameHeader::default();
    for step in 0..poses * every.max(1) {
        let Some(obs) = env.observation() else { break };
        let action = policy.act(obs);
        let Some(info) = env.step(action) else { break };
        path.push([info.pose.x, info.pose.y]);
        collided.push(info.collision);
        if step % every.max(1) == 0 && written < poses {
            let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
            env.write_frame(0, 0, &mut header, body)?;
            let v = layout.body(body);
            let name = |kind: &str| out.join(format!("view-{written:02}-{kind}.png"));
            if let Some(rgb) = v.rgb() {
                write_rgb_png(&name("rgb"), w, h, rgb)?;
            }
            if let Some(depth) = v.depth() {
                write_depth_png(&name("depth"), w, h, depth, config.sim.lidar_range)?;
            }
            if let Some(mask) = v.mask() {
                write_mask_png(&name("mask"), w, h, mask)?;
            }
            written += 1;
        }
        if info.done() {
            break;
        }
    }
    let result = EpisodeResult {
        spec: EpisodeSpec {
            index: 0,
            home: start.home,
            floor: start.floor,
            seed,
        },
        goal_class: start.goal_class,
        start_distance: start.start_distance,
        final_distance: env
            .observation()
            .map_or(start.start_distance, |o| o.distance),
        path_length: env.path_length(),
        success: false,
        steps: collided.len() as u32,
        collisions: collided.iter().filter(|&&c| c).count() as u32,
        path,
        collided,
    };
    if let Some((floor, _)) = env.floor_and_world() {
        write_episode_png(floor, start.home, &result, &out.join("path.png"))?;
    }
    println!(
        "{}",
        serde_json::json!({ "seed": seed, "home": start.home, "floor": start.floor, "goal_class": GOAL_CLASSES[start.goal_class as usize], "views": written, "out": out.display().to_string() })
    );
    Ok(())
}

/// Arguments of `eval`.
#[derive(Debug, clap::Args)]
struct EvalArgs {
    /// Policy: random, roomba, tgt (topological graph traversal), oracle, or learned.
    #[arg(long)]
    policy: String,
    /// Split: test (the fixed test homes), validation or train.
    #[arg(long, default_value = "test")]
    split: String,
    /// Collision mode: stuck or slide.
    #[arg(long, default_value = "stuck")]
    mode: String,
    /// Episodes per floor.
    #[arg(long, default_value_t = 10)]
    episodes_per_floor: usize,
    /// Checkpoint directory of a learned policy.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Write the report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write episode pictures and an index page here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes drawn (the first ones of the set).
    #[arg(long, default_value_t = 12)]
    pictures: usize,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Config file (TOML).
    #[arg(long)]
    config: Option<PathBuf>,
}

fn eval(a: EvalArgs) -> anyhow::Result<()> {
    use sacnav_collector::eval::{
        EvalPolicyName, EvalReport, episode_set, run_eval, write_episode_png,
    };
    use sacnav_collector::home::{Split, generate_home};
    let policy = match a.policy.as_str() {
        "random" => EvalPolicyName::Random,
        "roomba" => EvalPolicyName::Roomba,
        "tgt" => EvalPolicyName::Tgt,
        "oracle" => EvalPolicyName::Oracle,
        "learned" => match &a.checkpoint {
            None => bail!("--policy learned needs --checkpoint DIR"),
            Some(dir) if !dir.is_dir() => {
                bail!("checkpoint directory {} does not exist", dir.display())
            }
            Some(_) => EvalPolicyName::Learned,
        },
        other => bail!("unknown policy {other:?}; known: random, roomba, tgt, oracle, learned"),
    };
    let split = match a.split.as_str() {
        "test" => Split::Test,
        "validation" => Split::Validation,
        "train" => Split::Train,
        other => bail!("unknown split {other:?}; known: test, validation, train"),
    };
    let mut config = Config::load(a.config.as_deref())?;
    config.sim.collision = match a.mode.as_str() {
        "stuck" => CollisionMode::Stuck,
        "slide" => CollisionMode::Slide,
        other => bail!("unknown mode {other:?}; known: stuck, slide"),
    };
    let specs = episode_set(split, a.episodes_per_floor, &config.home);
    if specs.is_empty() {
        bail!(
            "the episode set is empty (--episodes-per-floor {})",
            a.episodes_per_floor
        );
    }
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let start = Instant::now();
    let results = match (policy, &a.checkpoint) {
        (EvalPolicyName::Learned, Some(dir)) => {
            let Some(ckpt) = sacnav_learner::resolve_checkpoint(dir) else {
                bail!(
                    "no complete checkpoint in {} (nor in its learner/checkpoints)",
                    dir.display()
                );
            };
            let spec = sacnav_learner::NavNetSpec::from_config(&config);
            let record =
                sacnav_learner::policy_bytes_from_checkpoint(&spec, &ckpt).with_context(|| {
                    format!(
                        "loading {} (evaluate with the config the learner trained with)",
                        ckpt.display()
                    )
                })?;
            eprintln!("eval: the learned policy of {}", ckpt.display());
            sacnav_collector::eval::run_eval_learned(&config, &record, &specs, threads)?
        }
        _ => run_eval(&config, policy, &specs, threads)?,
    };
    let secs = start.elapsed().as_secs_f64();
    let report = EvalReport::new(policy.name(), &a.split, &a.mode, &results);
    let table = report.markdown();
    println!("{table}");
    eprintln!(
        "{} episodes in {secs:.1} s on {threads} threads",
        results.len()
    );
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut index = format!(
            "# {} on the {} split ({} mode)\n\n{table}\n",
            policy.name(),
            a.split,
            a.mode
        );
        for r in results.iter().take(a.pictures) {
            let home = generate_home(r.spec.home, &config.home);
            let Some(floor) = home.floors.get(r.spec.floor as usize) else {
                continue;
            };
            let name = format!("episode-{:03}.png", r.spec.index);
            write_episode_png(floor, r.spec.home, r, &dir.join(&name))?;
            index.push_str(&format!(
                "## Episode {} — home {} floor {}, goal {}, {}\n\nSPL {:.2}, {} steps, {:.1} m driven for {:.1} m needed, {} collisions\n\n![episode {}]({name})\n\n",
                r.spec.index,
                r.spec.home,
                r.spec.floor,
                GOAL_CLASSES[r.goal_class as usize],
                if r.success { "success" } else { "failure" },
                sacnav_collector::eval::spl(r.success, r.start_distance, r.path_length),
                r.steps,
                r.path_length,
                r.start_distance,
                r.collisions,
                r.spec.index,
            ));
        }
        std::fs::write(dir.join("index.md"), index)
            .with_context(|| format!("writing {}", dir.display()))?;
    }
    Ok(())
}

fn rollout(
    seed: u64,
    steps: u32,
    json: &std::path::Path,
    policy: PolicyArg,
    config: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let config = Config::load(config)?;
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let start = env.reset(seed)?;
    let mut policy: Box<dyn Policy> = match policy {
        PolicyArg::Random => Box::new(RandomPolicy::new(seed, &config.sim)),
        PolicyArg::Roomba => Box::new(RoombaPolicy::new(seed, &config.sim)),
        PolicyArg::Learned => bail!(
            "rollout runs the scripted policies (random, roomba); the learned one acts in a run: sacnav-collector --source sim --policy learned --dir DIR"
        ),
    };
    let mut trajectory = Vec::new();
    for _ in 0..steps {
        let Some(obs) = env.observation() else { break };
        let action = policy.act(obs);
        let Some(info) = env.step(action) else { break };
        trajectory.push(serde_json::json!({
            "pose": [info.pose.x, info.pose.y, info.pose.yaw],
            "action": info.action,
            "reward": info.reward,
            "reward_parts": info.reward_parts,
            "collision": info.collision,
            "distance": info.distance,
            "success": info.success,
        }));
        if info.done() {
            break;
        }
    }
    let out = serde_json::json!({
        "seed": seed,
        "home": start.home,
        "floor": start.floor,
        "goal_class": GOAL_CLASSES[start.goal_class as usize],
        "start_distance": start.start_distance,
        "start_pose": [start.pose.x, start.pose.y, start.pose.yaw],
        "steps": trajectory,
    });
    std::fs::write(json, serde_json::to_string_pretty(&out)?)
        .with_context(|| format!("writing {}", json.display()))?;
    Ok(())
}

fn collect(args: Args) -> anyhow::Result<()> {
    let Some(dir) = args.dir.clone() else {
        bail!("--dir DIR is required")
    };
    let config = Config::load(args.config.as_deref())?;
    if !args.rate.is_finite() || args.rate < 0.0 {
        bail!(
            "--rate must be a non-negative number of frames per second, got {}",
            args.rate
        );
    }
    if !args.seconds.is_finite() || args.seconds < 0.0 {
        bail!("--seconds must be non-negative, got {}", args.seconds);
    }
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating run directory {}", dir.display()))?;
    check_layout_file(&dir, &config)?;
    let run = RunIpc::for_dir(&dir)?;

    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }

    if args.envs > 1 && args.source != Source::Sim {
        bail!("--envs {} needs --source sim", args.envs);
    }
    let Some(last_id) = args.id.checked_add(args.envs - 1) else {
        bail!(
            "--id {} with --envs {} overflows the collector ids",
            args.id,
            args.envs
        );
    };
    let first_episode = args.first_episode.unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        // Millisecond clock in the high bits: ids grow across restarts, 2^20 episodes each.
        (now.as_millis() as u64) << 20
    });
    let mut publishers = (args.id..=last_id)
        .map(|id| FramePublisher::connect(&run, &config, id))
        .collect::<Result<Vec<_>, _>>()?;
    let mut stepper = match args.source {
        Source::Synthetic => Stepper::Synthetic(SyntheticSource::new(
            &config.layout,
            args.id,
            first_episode,
            (
                config.collector.episode_len_min,
                config.collector.episode_len_max,
            ),
        )),
        Source::Sim => {
            let batch = SimBatch::new(
                &config,
                args.id,
                args.envs,
                first_episode,
                args.policy.into(),
                !args.no_camera,
            )?;
            Stepper::Sim(if args.policy == PolicyArg::Learned {
                batch.with_learned_policy(&run, &config)?
            } else {
                batch
            })
        }
    };

    let start = Instant::now();
    let period = (args.rate > 0.0).then(|| Duration::from_secs_f64(1.0 / args.rate));
    let deadline = (args.seconds > 0.0).then(|| start + Duration::from_secs_f64(args.seconds));
    let mut steps = 0u64;
    loop {
        if args.frames > 0 && steps >= args.frames {
            break;
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let delivered = match &mut stepper {
            Stepper::Synthetic(source) => {
                FrameSource::advance(source)?;
                publishers[0].publish(&stop, |h, body| FrameSource::write(source, h, body))?
            }
            Stepper::Sim(batch) => {
                batch.advance()?;
                publish_batch(batch, &mut publishers, &stop)?
            }
        };
        if !delivered {
            break;
        }
        steps += 1;
        if let Some(p) = period {
            let due = start + p.mul_f64(steps as f64);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let frames: u64 = publishers.iter().map(|p| p.stats().frames).sum();
    let summary = serde_json::json!({
        "collector": args.id,
        "envs": args.envs,
        "steps": steps,
        "frames": frames,
        "resends": publishers.iter().map(|p| p.stats().resends).sum::<u64>(),
        "reconnects": publishers.iter().map(|p| p.stats().reconnects).sum::<u64>(),
        "seconds": secs,
        "frames_per_s": frames as f64 / secs.max(1e-9),
        "policy_versions": match &stepper {
            Stepper::Sim(batch) => batch.policy_versions(),
            Stepper::Synthetic(_) => Vec::new(),
        },
        "frame_bytes": config.layout.frame_bytes(),
    });
    println!("{summary}");
    Ok(())
}

/// What a collector steps: one synthetic stream, or a batch of simulated environments.
enum Stepper {
    Synthetic(SyntheticSource),
    Sim(SimBatch),
}

/// Publishes the current frame of every lane of `batch`: one loaned sample per lane, all views
/// rendered into them at once, then sent. A lane whose frame reached no replay writes it again
/// alone until one takes it. False when stopped first.
fn publish_batch(
    batch: &mut SimBatch,
    publishers: &mut [FramePublisher],
    stop: &AtomicBool,
) -> anyhow::Result<bool> {
    let mut samples: Vec<FrameSample> = Vec::with_capacity(publishers.len());
    for p in publishers.iter_mut() {
        let Some(sample) = p.loan(stop)? else {
            return Ok(false);
        };
        samples.push(sample);
    }
    let mut headers = vec![<FrameHeader as bytemuck::Zeroable>::zeroed(); samples.len()];
    {
        let mut bodies: Vec<&mut [u8]> = samples.iter_mut().map(|s| s.payload_mut()).collect();
        batch.write_all(&mut headers, &mut bodies)?;
    }
    for (k, (mut sample, header)) in samples.into_iter().zip(headers).enumerate() {
        *sample.user_header_mut() = header;
        if !publishers[k].send(sample)?
            && !publishers[k].publish(stop, |h, body| batch.lane_mut(k).write(h, body))?
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Refuses to start when the replay of this run directory uses another frame layout.
fn check_layout_file(dir: &std::path::Path, config: &Config) -> anyhow::Result<()> {
    let path = dir.join("layout.txt");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let theirs = text.trim();
    let ours = config.layout.to_string();
    if theirs != ours {
        bail!(
            "frame layout mismatch: the replay in {} uses {theirs}, this collector's config gives {ours}",
            dir.display()
        );
    }
    Ok(())
}
