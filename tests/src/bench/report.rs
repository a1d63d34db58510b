//! The benchmark's results, one typed record per measured hop, as `--json` writes them.

use serde::{Deserialize, Serialize};

use super::peer::PeerFigures;
use super::python_figures::{PythonEnvFigures, PythonPublishFigures, PythonSampleFigures};
use super::replay_peers::ReplayPeersFigures;

/// One collector's publish rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PublishFigures {
    /// Frames published per second.
    pub frames_per_s: f64,
    /// The same in GB/s.
    pub gbps: f64,
}

/// Replay ingest with some collectors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IngestFigures {
    /// Collectors sending at once.
    pub collectors: u32,
    /// Frames stored per second.
    pub frames_per_s: f64,
    /// The same in GB/s.
    pub gbps: f64,
    /// Frames sent but not stored.
    pub lost: u64,
    /// Frames the replay refused.
    pub invalid: u64,
}

/// Frames through the bridge: export → zenoh over loopback TCP → import → replay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BridgeFigures {
    /// Collectors on the export's side.
    pub collectors: u32,
    /// Frames stored per second.
    pub frames_per_s: f64,
    /// The same in GB/s.
    pub gbps: f64,
    /// Frames sent but not stored.
    pub lost: u64,
    /// Frames the replay refused.
    pub invalid: u64,
    /// Over direct ingest with one collector, measured in the same run.
    pub vs_direct_ingest: f64,
}

/// Sampling a store that fits in the last-level cache, for reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CachedSampleFigures {
    /// Frames in the store.
    pub frames: u64,
    /// Milliseconds per batch.
    pub ms_per_batch: f64,
    /// Bytes copied per second, GB/s.
    pub gbps: f64,
}

/// The crop sampler in another process.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleFigures {
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop.
    pub crop_len: usize,
    /// Crops per second on the large store.
    pub crops_per_s: f64,
    /// Bytes copied per second on the large store, GB/s.
    pub gbps: f64,
    /// Milliseconds per batch on the small store (larger than the last-level cache).
    pub ms_per_batch_small: f64,
    /// Milliseconds per batch on the store ten times larger.
    pub ms_per_batch_large: f64,
    /// Frames of the small store.
    pub frames_small: u64,
    /// Frames of the large store.
    pub frames_large: u64,
    /// The last-level cache, bytes.
    pub last_level_cache_bytes: u64,
    /// The in-cache reference.
    pub cached: CachedSampleFigures,
    /// Crops retried because the writer rewrote them meanwhile.
    pub torn_retries: u64,
}

/// What one sampling worker measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleWorkerFigures {
    /// Batches sampled.
    pub batches: u64,
    /// Crops per second.
    pub crops_per_s: f64,
    /// Bytes copied per second, GB/s.
    pub gbps: f64,
    /// Milliseconds per batch.
    pub ms_per_batch: f64,
    /// Torn crops retried.
    pub torn: u64,
    /// Frames live in the store.
    pub live_frames: u64,
}

/// The serialising baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SocketFigures {
    /// Frames received, checked, per second.
    pub frames_per_s: f64,
    /// The same in GB/s of frame bytes.
    pub gbps: f64,
    /// The serializer.
    pub serializer: String,
}

/// Home generation with its navigation grid and one distance field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HomeFigures {
    /// Floors generated.
    pub floors: u32,
    /// Milliseconds per floor.
    pub ms_per_floor: f64,
    /// The slowest home's milliseconds per floor.
    pub worst_ms_per_floor: f64,
}

/// The simulator without images.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimFigures {
    /// Steps per second (physics, LiDAR, reward).
    pub steps_per_s: f64,
    /// Episodes started.
    pub episodes: u32,
    /// LiDAR scans per second.
    pub lidar_scans_per_s: f64,
    /// Rays per scan.
    pub lidar_rays: usize,
    /// Whether images were rendered (never here).
    pub images: bool,
    /// Home generation, milliseconds per floor.
    pub home_ms_per_floor: f64,
}

/// What one render worker measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RenderWorkerFigures {
    /// Views rendered and read back per second.
    pub renders_per_s: f64,
    /// The adapter.
    pub adapter: String,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
}

/// The camera renderer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RenderFigures {
    /// The adapter.
    pub adapter: String,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Single views per second, one lavapipe thread.
    pub steps_per_s_one_thread: f64,
    /// Single views per second, every thread.
    pub steps_per_s: f64,
    /// Views per second tiled 16 to a target, one thread.
    pub tiled_16_views_per_s_one_thread: f64,
    /// The same: steps of batched environments per second.
    pub batched_steps_per_s_one_thread: f64,
}

/// The full simulated collector step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CollectorFigures {
    /// Steps per second of every environment, batched.
    pub steps_per_s: f64,
    /// Environments batched.
    pub envs: u32,
    /// Steps per second with one environment.
    pub single_env_steps_per_s: f64,
    /// lavapipe threads.
    pub lavapipe_threads: u32,
    /// Whether the collector was pinned to one core.
    pub pinned_to_one_core: bool,
}

/// The full simulated collector step with the learned policy: one batched forward pass of a
/// preset's actor for every environment per step, on the collector's CPU core.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollectorLearnedFigures {
    /// The network preset (`small` or `paper`).
    pub preset: String,
    /// Steps per second of every environment, batched.
    pub steps_per_s: f64,
    /// Environments batched.
    pub envs: u32,
    /// Over the random policy's `collector.steps_per_s`, measured in the same run.
    pub vs_random: f64,
    /// Whether the collector was pinned to one core.
    pub pinned_to_one_core: bool,
}

/// What `sacnav-learner bench` printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnerFigures {
    /// The preset.
    pub preset: String,
    /// The backend.
    pub device: String,
    /// The adapter or CPU.
    pub adapter: String,
    /// Trained parameters.
    pub parameters: usize,
    /// Crops per batch.
    pub batch: usize,
    /// Steps per crop.
    pub crop_len: usize,
    /// Warm-up steps per crop.
    pub burn_in: usize,
    /// Timed updates.
    pub updates: usize,
    /// Median milliseconds per update.
    pub ms_per_update: f64,
    /// Median milliseconds of input preparation per update.
    pub ms_inputs_per_update: f64,
    /// Median milliseconds of the SAC update alone (no sampling, no input preparation).
    pub ms_update_only: f64,
    /// Updates per second.
    pub updates_per_s: f64,
    /// Sampled steps per second.
    pub sampled_steps_per_s: f64,
    /// Fraction of the time waiting for batches.
    pub wait_fraction: f64,
    /// The last update's statistics, as the learner reported them.
    pub last_update: serde_json::Value,
}

/// Ingest to the run directory's file system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiskIngestFigures {
    /// Collectors.
    pub collectors: u32,
    /// Frames stored per second.
    pub frames_per_s: f64,
    /// The same in GB/s.
    pub gbps: f64,
    /// Frames lost.
    pub lost: u64,
}

/// Ratios against the baselines measured in the same run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ratios {
    /// Best ingest (2+ collectors) over memcpy.
    pub ingest_vs_memcpy: f64,
    /// Ingest from one collector over memcpy.
    #[serde(default)]
    pub ingest_1_vs_memcpy: f64,
    /// Frames/s through the bridge over direct ingest (one collector each).
    pub bridge_vs_direct_ingest: f64,
    /// Sampler GB/s over memcpy.
    pub sample_vs_memcpy: f64,
    /// Large-store over small-store milliseconds per batch.
    pub large_vs_small_ms_per_batch: f64,
    /// One collector's zero-copy frames/s over the socket baseline's.
    pub zero_copy_vs_socket_frames: f64,
}

/// The targets, each met or not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// Ingest at least half of memcpy, nothing lost.
    pub ingest_at_least_0_5_memcpy_no_loss: bool,
    /// Ingest from one collector at least 0.6 of memcpy.
    #[serde(default)]
    pub ingest_1_collector_at_least_0_6_memcpy: bool,
    /// At least 10,000 frames/s through the bridge, nothing lost.
    pub bridge_at_least_10000_frames_no_loss: bool,
    /// Sampling at least 0.7 of memcpy.
    pub sample_at_least_0_7_memcpy: bool,
    /// A store ten times larger costs at most 1.25× per batch.
    pub large_batch_within_1_25_small: bool,
    /// Zero-copy at least three times the socket baseline.
    pub zero_copy_at_least_3x_socket: bool,
    /// Tiled rendering at least 1,500 steps/s on one core.
    pub render_at_least_1500_steps_one_core: bool,
    /// The full collector step at least 1,134 steps/s on one core.
    pub collector_at_least_1134_steps_one_core: bool,
    /// With the learned policy at least half the random policy's steps/s.
    pub collector_learned_at_least_0_5_random: bool,
    /// A small-preset update under 0.3 s.
    pub learner_small_update_under_0_3_s: bool,
    /// The learner waits for batches less than 5 % of the time.
    pub learner_wait_under_5_percent: bool,
    /// On a GPU: the paper preset consumes more steps per second than the paper's 8 GPUs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learner_paper_over_1134_sampled_steps_per_s: Option<bool>,
    /// With `--peer`: burn's update no slower than 1.5 × PyTorch's fastest on the same
    /// network and batch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learner_within_1_5x_pytorch: Option<bool>,
    /// With `--python`: NavVectorEnv's steps from Python at least 0.9 × the Rust collector's
    /// with the same environments and policy.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_env_at_least_0_9_rust: Option<bool>,
    /// With `--python`: crops through sacnav.Replay at least 0.9 × the Rust sampler's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_sample_at_least_0_9_rust: Option<bool>,
    /// With `--peers`: sacnav's ingest (1 and 2 writers) and crops at least 3 × TorchRL's at
    /// every capacity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_at_least_3x_torchrl: Option<bool>,
    /// With `--peers`: the same ahead of Reverb's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_ahead_of_reverb: Option<bool>,
}

/// Everything one benchmark run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Bytes per frame.
    pub frame_bytes: usize,
    /// The frame layout.
    pub layout: String,
    /// The median memcpy bandwidth, GB/s.
    pub memcpy_gbps: f64,
    /// Its three samples (start, middle, end).
    pub memcpy_samples_gbps: Vec<f64>,
    /// One collector's publish rate.
    pub publish: PublishFigures,
    /// Ingest with 1, 2 and 4 collectors.
    pub ingest: Vec<IngestFigures>,
    /// Ingest to the run directory's file system.
    pub ingest_disk: DiskIngestFigures,
    /// Frames from another iceoryx2 domain through the bridge.
    pub bridge: BridgeFigures,
    /// The sampler.
    pub sample: SampleFigures,
    /// The socket baseline.
    pub socket_baseline: SocketFigures,
    /// Home generation.
    pub home_generation: HomeFigures,
    /// The simulator.
    pub sim: SimFigures,
    /// The small preset's updates.
    pub learner: LearnerFigures,
    /// The paper preset's updates (none when the small one failed).
    pub learner_paper: Option<LearnerFigures>,
    /// With `--peer`: the same update in PyTorch, and burn's time over it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learner_peer: Option<PeerFigures>,
    /// The renderer.
    pub render: RenderFigures,
    /// The full collector step.
    pub collector: CollectorFigures,
    /// The full collector step with the learned policy, `small` preset.
    pub collector_learned: CollectorLearnedFigures,
    /// The same with the `paper` preset's network (reported, not judged: on a GPU machine
    /// it says how many collector cores one learner needs).
    pub collector_learned_paper: CollectorLearnedFigures,
    /// With `--python`: NavVectorEnv's steps from Python beside the Rust collector's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_env: Option<PythonEnvFigures>,
    /// With `--python`: a Python collector's published frames beside the Rust collector's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_publish: Option<PythonPublishFigures>,
    /// With `--python`: crops through sacnav.Replay beside the Rust sampler's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_sample: Option<PythonSampleFigures>,
    /// With `--peers`: sacnav's ingest and sampler beside TorchRL's and Reverb's replay.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_peers: Option<ReplayPeersFigures>,
    /// Ratios.
    pub ratios: Ratios,
    /// Targets.
    pub targets_met: Targets,
}
