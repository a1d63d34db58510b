//! What the learner builds from a [`NavNetSpec`]: the SAC learner of the network and the
//! transitions of a batch of crops.

use burn::tensor::Device;
use sacnav_policy::{NavEncoder, NavInput, NavInputError, NavNetSpec};
use sacnav_shared::CropBatch;
use sacnav_shared::{FrameLayout, LearnerConfig};

use crate::sac::{Sac, SacConfig};
use crate::transitions::{TransitionError, Transitions};

/// Why a batch of crops cannot train a navigation network.
#[derive(Debug, thiserror::Error)]
pub enum NavBatchError {
    /// The observations cannot be read.
    #[error(transparent)]
    Input(#[from] NavInputError),
    /// The crops hold no transitions.
    #[error(transparent)]
    Transitions(#[from] TransitionError),
}

/// Training a navigation network of a [`NavNetSpec`].
pub trait NavTraining {
    /// A learner of this network with the hyper-parameters of `learner`, on `device`, every
    /// weight drawn from `seed`.
    fn sac(&self, learner: &LearnerConfig, device: &Device, seed: u64) -> Sac<NavEncoder>;

    /// The transitions of `crops` (frames of `layout`) on `device`, the burn-in steps only
    /// warming up the LSTM.
    fn transitions(
        &self,
        crops: &CropBatch,
        layout: &FrameLayout,
        device: &Device,
    ) -> Result<Transitions<NavInput>, NavBatchError>;
}

impl NavTraining for NavNetSpec {
    fn sac(&self, learner: &LearnerConfig, device: &Device, seed: u64) -> Sac<NavEncoder> {
        let config = SacConfig::from_learner(learner, self.hidden.clone());
        Sac::new(config, 2, device, seed, |d, s| {
            self.encoder.init_seeded(d, s)
        })
    }

    fn transitions(
        &self,
        crops: &CropBatch,
        layout: &FrameLayout,
        device: &Device,
    ) -> Result<Transitions<NavInput>, NavBatchError> {
        let input = &self.encoder.input;
        let obs = NavInput::from_crops(crops, layout, input, device)?.with_burn_in(self.burn_in);
        Ok(Transitions::with_burn_in(
            crops,
            &input.actions,
            obs,
            device,
            self.burn_in,
        )?)
    }
}
