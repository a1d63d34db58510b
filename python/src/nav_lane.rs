//! One environment of a [`crate::nav_core::NavCore`]: its episode stream (training homes
//! seeded as a Rust collector's, or a held-out split's fixed episode set) and what it has
//! done in the current episode.

use std::sync::Arc;

use sacnav_sim::{Env, EpisodeSpec, EpisodeStart, ResetError, StepInfo, episode_seed};

/// Where a lane's episodes come from.
#[derive(Debug, Clone)]
pub(crate) enum EpisodeStream {
    /// Training homes: episode `e` of collector `c` is reset with the seed a Rust collector
    /// uses for it ([`sacnav_sim::episode_seed`], as the Rust collector does).
    Train,
    /// The fixed episodes of a held-out split; lane `k` of `n` runs episodes `k`, `k + n`, …
    /// of the set, then starts over.
    HeldOut(Arc<Vec<EpisodeSpec>>),
}

/// How an episode ended, for the step's `info`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct EpisodeEnd {
    pub(crate) success: bool,
    pub(crate) spl: f32,
    pub(crate) distance: f32,
    pub(crate) collisions: u32,
    pub(crate) steps: u32,
    pub(crate) episode_return: f32,
    pub(crate) path_length: f32,
    pub(crate) shortest_path: f32,
    pub(crate) start: EpisodeStart,
    pub(crate) episode_id: u64,
    /// The episode's place in its held-out set (`None` for training episodes).
    pub(crate) set_index: Option<usize>,
}

/// One environment and its episode bookkeeping.
pub(crate) struct NavLane {
    pub(crate) env: Env,
    pub(crate) collector_id: u32,
    pub(crate) episode_id: u64,
    stream: EpisodeStream,
    lane: usize,
    lanes: usize,
    /// Episodes of the held-out set this lane has started since the last reset.
    held_out_started: usize,
    started: bool,
    /// The episode ended; the next step starts the next one (Gymnasium's next-step autoreset).
    pub(crate) needs_reset: bool,
    set_index: Option<usize>,
    steps: u32,
    collisions: u32,
    episode_return: f32,
}

impl NavLane {
    pub(crate) fn new(
        env: Env,
        collector_id: u32,
        first_episode: u64,
        stream: EpisodeStream,
        lane: usize,
        lanes: usize,
    ) -> Self {
        Self {
            env,
            collector_id,
            episode_id: first_episode,
            stream,
            lane,
            lanes,
            held_out_started: 0,
            started: false,
            needs_reset: true,
            set_index: None,
            steps: 0,
            collisions: 0,
            episode_return: 0.0,
        }
    }

    /// Where its episodes come from.
    pub(crate) fn stream(&self) -> &EpisodeStream {
        &self.stream
    }

    /// The current episode's place in its held-out set (`None` on training homes).
    pub(crate) fn set_index(&self) -> Option<usize> {
        self.set_index
    }

    /// Restarts the stream: training lanes at episode `first_episode` (when given), held-out
    /// lanes at their first episode of the set.
    pub(crate) fn restart(&mut self, first_episode: Option<u64>) {
        if let Some(e) = first_episode {
            self.episode_id = e;
            self.started = false;
        }
        self.held_out_started = 0;
        self.needs_reset = true;
    }

    /// Starts the lane's next episode.
    pub(crate) fn begin_episode(&mut self) -> Result<EpisodeStart, ResetError> {
        let start = match &self.stream {
            EpisodeStream::Train => {
                if self.started {
                    self.episode_id += 1;
                }
                self.started = true;
                self.set_index = None;
                self.env
                    .reset(episode_seed(self.collector_id, self.episode_id))?
            }
            EpisodeStream::HeldOut(specs) => {
                let i = (self.lane + self.held_out_started * self.lanes) % specs.len().max(1);
                let spec = specs[i];
                self.held_out_started += 1;
                self.episode_id = spec.index as u64;
                self.set_index = Some(spec.index);
                self.env
                    .reset_home(spec.home, Some(spec.floor), spec.seed)?
            }
        };
        self.needs_reset = false;
        self.steps = 0;
        self.collisions = 0;
        self.episode_return = 0.0;
        Ok(start)
    }

    /// Applies `action` (already checked finite); `None` when no episode runs. With the step,
    /// how the episode ended if it did.
    pub(crate) fn step(&mut self, action: [f32; 2]) -> Option<(StepInfo, Option<EpisodeEnd>)> {
        let info = self.env.step(action)?;
        self.steps += 1;
        self.collisions += u32::from(info.collision);
        self.episode_return += info.reward;
        if !info.done() {
            return Some((info, None));
        }
        self.needs_reset = true;
        let start = self.env.start()?;
        // SPL's o_i as sacnav-eval takes it: the any-angle shortest path, or the start's
        // geodesic distance where the start is off the grid.
        let shortest_path = self
            .env
            .shortest_path()
            .map_or(start.start_distance, |p| p.length);
        let path_length = self.env.path_length();
        Some((
            info,
            Some(EpisodeEnd {
                success: info.success,
                spl: sacnav_sim::spl(info.success, shortest_path, path_length),
                distance: info.distance,
                collisions: self.collisions,
                steps: self.steps,
                episode_return: self.episode_return,
                path_length,
                shortest_path,
                start,
                episode_id: self.episode_id,
                set_index: self.set_index,
            }),
        ))
    }
}
