//! A learned navigation policy fed with the frame of each observation, as the learner trains
//! on them, its network on a thread of its own: one lane (evaluation) or a collector's lanes
//! in one batched pass.

use sacnav_shared::{Config, FrameHeader};

use crate::nav_net_spec::NavNetSpec;
use crate::nav_policy::{NavPolicy, NavPolicyError};

/// Why a frame policy cannot start or take its weights.
#[derive(Debug, thiserror::Error)]
pub enum FramePolicyError {
    /// The policy's thread could not be started.
    #[error("starting the policy thread")]
    Thread(#[source] rayon::ThreadPoolBuildError),
    /// The weights were refused.
    #[error(transparent)]
    Policy(#[from] NavPolicyError),
}

/// A [`NavPolicy`] with a scratch frame of the current observation for it to read, run on a
/// one-thread pool: a collector or an evaluation worker has one core, and burn's CPU backend
/// would otherwise spread every small operation over all of them, contending with the other
/// collectors, workers and the learner.
pub struct FramePolicy {
    policy: NavPolicy,
    header: FrameHeader,
    body: Vec<u64>,
    pool: rayon::ThreadPool,
}

impl std::fmt::Debug for FramePolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FramePolicy")
            .field("policy", &self.policy)
            .finish_non_exhaustive()
    }
}

impl FramePolicy {
    /// A freshly initialised one-lane network of `spec` on burn's CPU backend, reading frames
    /// of `config`'s layout, its sampling noise seeded by `seed`; load weights through
    /// [`FramePolicy::policy_mut`].
    pub fn new(spec: &NavNetSpec, config: &Config, seed: u64) -> Result<Self, FramePolicyError> {
        Self::with_lanes(spec, config, seed, 1)
    }

    /// The same for `lanes` episodes stepped together ([`FramePolicy::act_frames`]).
    pub fn with_lanes(
        spec: &NavNetSpec,
        config: &Config,
        seed: u64,
        lanes: usize,
    ) -> Result<Self, FramePolicyError> {
        let device = burn::tensor::Device::flex();
        Ok(Self {
            policy: NavPolicy::with_lanes(spec, config, &device, seed, lanes),
            header: bytemuck::Zeroable::zeroed(),
            // Frame bodies are whole 8-byte words (the layout aligns every modality).
            body: vec![0; config.layout.body_bytes() / 8],
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "policy".into())
                .build()
                .map_err(FramePolicyError::Thread)?,
        })
    }

    /// The network.
    pub fn policy(&self) -> &NavPolicy {
        &self.policy
    }

    /// The network, to load weights or reset its state.
    pub fn policy_mut(&mut self) -> &mut NavPolicy {
        &mut self.policy
    }

    /// Every lane's action for its observation frame, `frames[k]` for lane `k`, in one
    /// forward pass on the policy's thread.
    pub fn act_frames(
        &mut self,
        frames: &[(&FrameHeader, &[u8])],
    ) -> Result<Vec<[f32; 2]>, NavPolicyError> {
        let policy = &mut self.policy;
        self.pool.install(|| policy.act_lanes(frames))
    }

    /// The action of a one-lane policy for the observation that `observe` writes as a frame
    /// into the scratch header and body (it returns false when there is none: then `None`).
    pub fn act_with<E: From<NavPolicyError>>(
        &mut self,
        observe: impl FnOnce(&mut FrameHeader, &mut [u8]) -> Result<bool, E>,
    ) -> Result<Option<[f32; 2]>, E> {
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut self.body);
        if !observe(&mut self.header, body)? {
            return Ok(None);
        }
        let (policy, header) = (&mut self.policy, &self.header);
        Ok(Some(self.pool.install(|| policy.act(header, body))?))
    }
}
