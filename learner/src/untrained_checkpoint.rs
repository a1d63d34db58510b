//! A checkpoint of a navigation learner that has not learned anything yet.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use sacnav_policy::NavNetSpec;
use sacnav_shared::{CheckpointError, Config, write_checkpoint};

use crate::sac::{Sac, SacConfig};

/// Writes checkpoint `updates` of an untrained learner of `config`'s network into `root` (a
/// checkpoints folder), as `sacnav-learner run` writes its checkpoints, keeping the two
/// newest: a learned policy to evaluate or watch before any training (the evaluation's and
/// the viewer's tests use one). Returns the checkpoint's folder.
pub fn write_untrained_checkpoint(
    config: &Config,
    root: &Path,
    updates: u64,
) -> Result<PathBuf, CheckpointError> {
    let spec = NavNetSpec::from_config(config);
    let device = Device::flex();
    let sac_config = SacConfig {
        hidden: spec.hidden.clone(),
        ..SacConfig::default()
    };
    let encoder = spec.encoder.clone();
    let sac = Sac::new(sac_config, 2, &device, 3, |d, _| encoder.init(d));
    write_checkpoint(root, updates, 2, |d| sac.save(d))
}
