//! One evaluation episode advanced a step at a time.

use sacnav_sim::{Env, EpisodeStart, ResetError, StepInfo};

use crate::metrics::EpisodeResult;
use sacnav_sim::EpisodeSpec;

/// An episode of an episode set as it runs: what [`run_episode`](crate::run_episode) loops
/// over, and what a video draws between steps. The environment is lent to each call, so a
/// policy can act on it in between.
#[derive(Debug, Clone)]
pub struct EpisodeRun {
    spec: EpisodeSpec,
    start: EpisodeStart,
    shortest_path: f32,
    path: Vec<[f32; 2]>,
    collided: Vec<bool>,
    last: Option<StepInfo>,
    episode_return: f32,
}

impl EpisodeRun {
    /// Starts episode `spec` in `env` (its home, floor and seed).
    pub fn start(env: &mut Env, spec: &EpisodeSpec) -> Result<Self, ResetError> {
        let start = env.reset_home(spec.home, Some(spec.floor), spec.seed)?;
        // SPL's o_i: the any-angle shortest path, or the field's geodesic where the start is
        // off the grid (it never is for a drawn start).
        let shortest_path = env
            .shortest_path()
            .map_or(start.start_distance, |p| p.length);
        Ok(Self {
            spec: *spec,
            start,
            shortest_path,
            path: vec![[start.pose.x, start.pose.y]],
            collided: Vec::new(),
            last: None,
            episode_return: 0.0,
        })
    }

    /// Applies `action` in `env`; `None` once the episode is over (nothing is applied then).
    pub fn step(&mut self, env: &mut Env, action: [f32; 2]) -> Option<StepInfo> {
        if !env.running() {
            return None;
        }
        let info = env.step(action)?;
        self.path.push([info.pose.x, info.pose.y]);
        self.collided.push(info.collision);
        self.episode_return += info.reward;
        self.last = Some(info);
        Some(info)
    }

    /// The episode's place in its set.
    pub fn spec(&self) -> &EpisodeSpec {
        &self.spec
    }

    /// How it started.
    pub fn start_info(&self) -> &EpisodeStart {
        &self.start
    }

    /// Positions so far, the start first.
    pub fn path(&self) -> &[[f32; 2]] {
        &self.path
    }

    /// Whether each step so far collided.
    pub fn collided(&self) -> &[bool] {
        &self.collided
    }

    /// The last step, `None` before the first.
    pub fn last(&self) -> Option<&StepInfo> {
        self.last.as_ref()
    }

    /// Steps taken.
    pub fn steps(&self) -> u32 {
        self.last.map_or(0, |i| i.step + 1)
    }

    /// Sum of the rewards so far.
    pub fn episode_return(&self) -> f32 {
        self.episode_return
    }

    /// Collisions so far.
    pub fn collisions(&self) -> u32 {
        self.collided.iter().filter(|&&c| c).count() as u32
    }

    /// Whether the goal was reached.
    pub fn success(&self) -> bool {
        self.last.is_some_and(|i| i.success)
    }

    /// The episode scored so far (final once `env` stops running); `env` is the one it ran
    /// in, for the length driven.
    pub fn result(&self, env: &Env) -> EpisodeResult {
        EpisodeResult {
            spec: self.spec,
            goal_class: self.start.goal_class,
            start_distance: self.start.start_distance,
            shortest_path: self.shortest_path,
            final_distance: self.last.map_or(self.start.start_distance, |i| i.distance),
            path_length: env.path_length(),
            success: self.success(),
            steps: self.steps(),
            collisions: self.collisions(),
            path: self.path.clone(),
            collided: self.collided.clone(),
        }
    }
}
