//! The config file as written: one TOML document of tables, every table and field optional.

use serde::{Deserialize, Serialize};

use crate::bridge_config::BridgeConfig;
use crate::collector_config::CollectorConfig;
use crate::home_config::HomeConfig;
use crate::layout::LayoutConfig;
use crate::learner_config::LearnerConfig;
use crate::replay_config::ReplayConfig;
use crate::sampler_config::SamplerConfig;
use crate::sim_config::SimConfig;

/// The config file as written (every table and field may be left out); [`Config`](crate::Config)
/// is it checked, with the frame layout computed.
///
/// ```toml
/// [layout]            # frame layout, see LayoutConfig
/// width = 64
/// height = 64
/// [replay]
/// storage = "shm"     # "shm": shards on /dev/shm (tmpfs), "dir": in the run directory
/// capacity_mib = 1024 # total shard size
/// shard_count = 4
/// max_unroll = 100
/// [collector]
/// episode_len_min = 5
/// episode_len_max = 250
/// [sampler]
/// crop_len = 20
/// batch = 32
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConfigFile {
    /// `[layout]`.
    pub layout: LayoutConfig,
    /// `[replay]`.
    pub replay: ReplayConfig,
    /// `[collector]`.
    pub collector: CollectorConfig,
    /// `[sampler]`.
    pub sampler: SamplerConfig,
    /// `[home]`.
    pub home: HomeConfig,
    /// `[sim]`.
    pub sim: SimConfig,
    /// `[learner]`.
    pub learner: LearnerConfig,
    /// `[bridge]`.
    pub bridge: BridgeConfig,
}
