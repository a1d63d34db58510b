//! Serving a fixed policy to a run's collectors without training: the actor of a checkpoint,
//! or the untrained network, published once on the weights service and kept there.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use sacnav_policy::{
    NavNetSpec, NavPolicyError, policy_bytes_from_checkpoint, policy_to_bytes, resolve_checkpoint,
};
use sacnav_shared::{
    Config, ConfigError, RunDir, RunIpc, RunIpcError, WeightsPublishError, WeightsPublisher,
};

/// Arguments of `sacnav-learner publish`.
#[derive(Debug, Clone, clap::Args)]
pub struct PublishArgs {
    /// Run directory whose collectors get the weights.
    #[arg(long)]
    pub dir: PathBuf,
    /// Config file (TOML); default: the run directory's `config.toml` if the replay wrote
    /// one, else the built-in defaults. Its `[learner]` table names the network.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The actor to serve: a checkpoint, a checkpoints folder or a run directory (its newest
    /// complete checkpoint). Default: the untrained network.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
}

/// Why a policy could not be served.
#[derive(Debug, thiserror::Error)]
pub enum PublishPolicyError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// No complete checkpoint was found where one was named.
    #[error("no complete checkpoint in {0}")]
    NoCheckpoint(String),
    /// The checkpoint's actor could not be read.
    #[error(transparent)]
    Policy(#[from] NavPolicyError),
    /// The run's iceoryx2 resources could not be set up.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The weights could not be published.
    #[error(transparent)]
    Publish(#[from] WeightsPublishError),
}

/// What was served.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct PublishSummary {
    /// The checkpoint served (none: the untrained network).
    pub checkpoint: Option<String>,
    /// Bytes of the blob.
    pub bytes: usize,
    /// The version the collectors see.
    pub version: u64,
}

/// Publishes the actor `args` name as version 1 and keeps it on the weights service (late
/// collectors get it too) until `stop` is set.
pub fn publish_policy(
    args: &PublishArgs,
    stop: &AtomicBool,
) -> Result<PublishSummary, PublishPolicyError> {
    let run_dir = RunDir::new(&args.dir);
    let config = Config::load(run_dir.config_or(args.config.clone()).as_deref())?;
    let spec = NavNetSpec::from_config(&config);
    let (blob, checkpoint) = match &args.checkpoint {
        Some(path) => {
            let ckpt = resolve_checkpoint(path)
                .ok_or_else(|| PublishPolicyError::NoCheckpoint(path.display().to_string()))?;
            (
                policy_bytes_from_checkpoint(&spec, &ckpt)?,
                Some(ckpt.display().to_string()),
            )
        }
        None => {
            let device = burn::tensor::Device::flex();
            (policy_to_bytes(&spec.actor(&device))?, None)
        }
    };
    run_dir.create().map_err(|source| RunIpcError::Dir {
        dir: args.dir.display().to_string(),
        source,
    })?;
    let run = RunIpc::for_dir(&args.dir)?;
    let mut publisher = WeightsPublisher::connect(&run, spec.hash(&config))?;
    let version = 1;
    publisher.publish(version, &blob)?;
    let summary = PublishSummary {
        checkpoint,
        bytes: blob.len(),
        version,
    };
    tracing::info!(
        "serving {} ({} bytes) as version {version} until SIGINT/SIGTERM",
        summary
            .checkpoint
            .as_deref()
            .unwrap_or("the untrained network"),
        summary.bytes
    );
    while !stop.load(Ordering::Relaxed) {
        publisher.serve_late_subscribers();
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(summary)
}
