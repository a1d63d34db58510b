//! The learned policy of a collector's lanes: the weights it listens for and one network that
//! steps every lane in one batched forward pass on the lanes' observation frames.

use sacnav_policy::{FramePolicy, NavNetSpec};
use sacnav_shared::{Config, FrameHeader, RunIpc, WeightsSubscribeError, WeightsSubscriber};

use crate::frame_source::SourceError;

/// One network for all lanes of a collector, with an LSTM state per lane.
///
/// Until the first weights arrive it does not act (the lanes' random policies drive); newer
/// weights are swapped in between steps as they arrive, for every lane at once.
pub struct LearnedLanes {
    weights: WeightsSubscriber,
    policy: Option<FramePolicy>,
    spec: NavNetSpec,
    config: Config,
    seed: u64,
    lanes: usize,
    /// Blobs that passed their checksum but did not decode as this network's weights.
    undecodable: u64,
}

impl std::fmt::Debug for LearnedLanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LearnedLanes")
            .field("lanes", &self.lanes)
            .field("version", &self.version())
            .finish_non_exhaustive()
    }
}

impl LearnedLanes {
    /// Joins run `run`'s weights service for `lanes` lanes of the collector whose first id is
    /// `first_id`; the network's sampling noise is seeded by `seed`.
    pub fn connect(
        run: &RunIpc,
        config: &Config,
        first_id: u32,
        lanes: usize,
        seed: u64,
    ) -> Result<Self, WeightsSubscribeError> {
        let spec = NavNetSpec::from_config(config);
        let weights = WeightsSubscriber::connect(
            run,
            &format!("collector-{first_id}-weights"),
            spec.hash(config),
        )?;
        Ok(Self {
            weights,
            policy: None,
            spec,
            config: config.clone(),
            seed,
            lanes,
            undecodable: 0,
        })
    }

    /// Takes the newest weights if new ones came (building the network for the first).
    pub fn refresh(&mut self, collector_id: u32) -> Result<(), SourceError> {
        let Some((version, bytes)) = self.weights.newest() else {
            return Ok(());
        };
        let policy = match &mut self.policy {
            Some(p) => p,
            None => self.policy.insert(FramePolicy::with_lanes(
                &self.spec,
                &self.config,
                self.seed,
                self.lanes,
            )?),
        };
        if let Err(e) = policy.policy_mut().load(&bytes, version) {
            // The weights acting so far stay.
            self.undecodable += 1;
            tracing::warn!(
                collector_id,
                "refusing policy weights version {version}: {e}"
            );
        }
        if policy.policy().version() == 0 {
            self.policy = None;
        }
        Ok(())
    }

    /// Whether weights arrived, so that the network acts.
    pub fn is_acting(&self) -> bool {
        self.policy.is_some()
    }

    /// Lane `lane`'s episode started: its LSTM state starts from zero at its next step.
    pub fn episode_started(&mut self, lane: usize) {
        if let Some(p) = self.policy.as_mut() {
            p.policy_mut().reset_lane(lane);
        }
    }

    /// Weight blobs refused so far: failing their checks (network, length, checksum) or not
    /// decoding as the network's weights.
    pub fn refused(&self) -> u64 {
        self.weights.refused() + self.undecodable
    }

    /// The version of the weights acting now (0: none yet).
    pub fn version(&self) -> u64 {
        self.policy.as_ref().map_or(0, |p| p.policy().version())
    }

    /// Every lane's action for its observation frame (`frames[k]`: lane `k`'s header and
    /// body, where they were rendered), in one forward pass; `None` before any weights
    /// arrived.
    pub fn act(
        &mut self,
        frames: &[(&FrameHeader, &[u8])],
    ) -> Result<Option<Vec<[f32; 2]>>, SourceError> {
        let Some(policy) = self.policy.as_mut() else {
            return Ok(None);
        };
        Ok(Some(policy.act_frames(frames)?))
    }
}
