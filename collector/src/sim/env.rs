//! The navigation environment: episodes in generated homes, the paper's reward and success,
//! observations written straight into frames.

use std::sync::{Arc, Mutex, MutexGuard};

use sacnav_shared::{
    Config, FrameFlags, FrameHeader, FrameLayout, LIDAR_RAYS, SplitMix64, body_checksum,
};
use serde::Serialize;

use super::reward::RewardParts;
use super::world::{CAMERA_FOV, Pose2, World, wrap_angle};
use crate::home::{DistanceField, Floor, FloorNav, Split, generate_home};
use crate::render::{RenderError, Renderer, View};

/// Homes (floors) kept ready, with their physics and navigation data.
const CACHED_FLOORS: usize = 8;
/// Fraction of the image width, centred, in which the goal must appear for success.
const SUCCESS_IMAGE_FRACTION: f32 = 0.2;
/// Random cells tried per goal class when drawing a start.
const START_TRIES: usize = 400;
/// Homes tried before `reset` gives up.
const HOME_TRIES: usize = 16;

/// Which step limit applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeMode {
    /// `sim.collect_steps` per episode.
    Collect,
    /// `sim.eval_steps` per episode.
    Eval,
}

/// What the robot senses at a step (images come from the renderer, not here).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Pose (not an input of the policy; for logging and frames).
    pub pose: Pose2,
    /// LiDAR points, agent frame.
    pub lidar: Vec<[f32; 3]>,
    /// The previous action (zero at the start).
    pub prev_action: [f32; 2],
    /// Whether the previous action collided.
    pub collided: bool,
    /// Goal class.
    pub goal_class: u32,
    /// Geodesic distance to the goal's success region, metres.
    pub distance: f32,
}

impl Observation {
    /// Smallest LiDAR range within ±15° of the heading.
    pub fn front_clearance(&self) -> f32 {
        self.lidar
            .iter()
            .filter(|p| p[1].atan2(p[0]).abs() <= 15f32.to_radians())
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .fold(f32::INFINITY, f32::min)
    }
}

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepInfo {
    /// Index of the step (0 for the first action of an episode).
    pub step: u32,
    /// Pose after the step.
    pub pose: Pose2,
    /// The action applied (clipped to the limits).
    pub action: [f32; 2],
    /// Reward.
    pub reward: f32,
    /// Its terms.
    pub reward_parts: RewardParts,
    /// Whether the motion was blocked.
    pub collision: bool,
    /// Geodesic distance to the goal after the step.
    pub distance: f32,
    /// Whether the goal was reached (the episode ends).
    pub success: bool,
    /// Whether the step limit ended the episode.
    pub truncated: bool,
}

impl StepInfo {
    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.success || self.truncated
    }
}

/// What `reset` drew.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpisodeStart {
    /// Home seed.
    pub home: u64,
    /// Floor of that home.
    pub floor: u32,
    /// Goal class.
    pub goal_class: u32,
    /// Start pose.
    pub pose: Pose2,
    /// Geodesic distance from the start to the goal's success region (the shortest path
    /// length of SPL).
    pub start_distance: f32,
}

/// Why an episode could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResetError {
    /// No home tried had a reachable goal at an allowed distance.
    #[error(
        "no start within {min}..={max} m of a reachable goal in {tries} homes drawn from seed {seed}"
    )]
    NoStart {
        /// Seed of the reset.
        seed: u64,
        /// Homes tried.
        tries: usize,
        /// sim.min_start_distance.
        min: f32,
        /// sim.max_start_distance.
        max: f32,
    },
}

struct FloorSim {
    floor: Floor,
    world: World,
    nav: FloorNav,
}

struct Episode {
    sim: Arc<FloorSim>,
    field: Arc<DistanceField>,
    goals: Vec<usize>,
    start: EpisodeStart,
    obs: Observation,
    steps: u32,
    path_length: f32,
    done: bool,
    last: Option<(Observation, StepInfo)>,
}

/// The environment: `reset(seed)` draws a home, floor, goal and start; `step(action)` moves
/// the robot, scores the step and senses again. Deterministic for a seed.
pub struct Env {
    config: Config,
    mode: EpisodeMode,
    cache: Vec<((u64, u32), Arc<FloorSim>)>,
    episode: Option<Episode>,
    camera: Option<Camera>,
}

/// The renderer of an environment (its own, or one shared by the environments of a batch),
/// the floor slot it draws this environment's floor from, the floor that slot holds, and a
/// scratch frame body.
struct Camera {
    renderer: Arc<Mutex<Renderer>>,
    slot: usize,
    floor: Option<(u64, u32)>,
    scratch: Vec<u64>,
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("mode", &self.mode)
            .field("start", &self.episode.as_ref().map(|e| e.start))
            .finish()
    }
}

impl Env {
    /// An environment with `config`'s home, robot and episode settings.
    pub fn new(config: &Config, mode: EpisodeMode) -> Self {
        Self {
            config: config.clone(),
            mode,
            cache: Vec::new(),
            episode: None,
            camera: None,
        }
    }

    /// Turns the camera on: frames get rendered RGB, depth and goal mask, and success is
    /// decided on the rendered mask (goal pixels in the central 20 % of the image columns).
    pub fn enable_camera(&mut self) -> Result<(), RenderError> {
        let (w, h) = self.config.layout.image_size();
        let renderer = Renderer::new(w as u32, h as u32)?;
        self.share_camera(Arc::new(Mutex::new(renderer)), 0);
        Ok(())
    }

    /// Turns the camera on with a renderer shared by several environments (a batch), this one
    /// drawing its floor from floor slot `slot` of it: each environment needs its own slot.
    pub fn share_camera(&mut self, renderer: Arc<Mutex<Renderer>>, slot: usize) {
        self.camera = Some(Camera {
            renderer,
            slot,
            floor: None,
            scratch: vec![0; self.config.layout.body_bytes() / 8],
        });
    }

    /// Whether the camera is on.
    pub fn camera_enabled(&self) -> bool {
        self.camera.is_some()
    }

    /// Makes the renderer hold the current floor.
    fn sync_camera(&mut self) {
        let (Some(cam), Some(e)) = (self.camera.as_mut(), self.episode.as_ref()) else {
            return;
        };
        let key = (e.start.home, e.start.floor);
        if cam.floor != Some(key) {
            lock(&cam.renderer).set_floor_slot(cam.slot, &e.sim.floor);
            cam.floor = Some(key);
        }
    }

    /// The camera view of the frame [`Env::write_frame`] would write now (the observation of
    /// the last step), with this environment's floor loaded into its slot; `None` when the
    /// camera is off or no step was taken. For rendering several environments in one batch.
    pub fn frame_view(&mut self) -> Option<View> {
        self.sync_camera();
        let slot = self.camera.as_ref()?.slot;
        let (obs, _) = self.episode.as_ref()?.last.as_ref()?;
        Some(View {
            pose: obs.pose,
            goal_class: obs.goal_class,
            slot,
        })
    }

    /// Whether the rendered goal mask at `pose` has a goal pixel in the central columns.
    fn mask_success(&mut self, pose: Pose2, goal: u32) -> Result<bool, RenderError> {
        let Some(mut scratch) = self.camera.as_mut().map(|c| std::mem::take(&mut c.scratch)) else {
            return Ok(false);
        };
        let rendered = self.render_view(pose, goal, bytemuck::cast_slice_mut(&mut scratch));
        let layout = &self.config.layout;
        let seen = rendered.map(|()| {
            let body: &[u8] = bytemuck::cast_slice(&scratch);
            let (w, h) = layout.image_size();
            let lo = ((1.0 - SUCCESS_IMAGE_FRACTION) / 2.0 * w as f32).floor() as usize;
            let hi = ((1.0 + SUCCESS_IMAGE_FRACTION) / 2.0 * w as f32).ceil() as usize;
            layout.body(body).mask().is_some_and(|mask| {
                (0..h).any(|y| mask[y * w + lo..y * w + hi.min(w)].contains(&1))
            })
        });
        if let Some(c) = self.camera.as_mut() {
            c.scratch = scratch;
        }
        seen
    }

    /// Renders the camera's view from `pose`, with the mask of `goal_class`, straight into
    /// `body` (one readback per image), the camera holding the current floor; nothing when the
    /// camera is off.
    fn render_view(
        &mut self,
        pose: Pose2,
        goal_class: u32,
        body: &mut [u8],
    ) -> Result<(), RenderError> {
        self.sync_camera();
        let Some(cam) = self.camera.as_ref() else {
            return Ok(());
        };
        let view = View {
            pose,
            goal_class,
            slot: cam.slot,
        };
        lock(&cam.renderer).render_batch(&[view], &self.config.layout, &mut [body])
    }

    /// The frame layout observations are written in.
    pub fn layout(&self) -> &FrameLayout {
        &self.config.layout
    }

    fn floor_sim(&mut self, home: u64, floor: u32) -> Option<Arc<FloorSim>> {
        if let Some(i) = self.cache.iter().position(|(k, _)| *k == (home, floor)) {
            let hit = self.cache.remove(i);
            let sim = Arc::clone(&hit.1);
            self.cache.push(hit);
            return Some(sim);
        }
        let h = generate_home(home, &self.config.home);
        let floor_data = h.floors.into_iter().nth(floor as usize)?;
        let sim = Arc::new(FloorSim {
            world: World::new(&floor_data, &self.config.sim),
            nav: FloorNav::new(&floor_data),
            floor: floor_data,
        });
        if self.cache.len() >= CACHED_FLOORS {
            self.cache.remove(0);
        }
        self.cache.push(((home, floor), Arc::clone(&sim)));
        Some(sim)
    }

    /// Starts an episode in a training home drawn from `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<EpisodeStart, ResetError> {
        let mut rng = SplitMix64::new(seed ^ 0x00E9_150D_E000);
        for _ in 0..HOME_TRIES {
            let home = rng.below(Split::TRAIN_END);
            if let Some(start) = self.reset_in(home, None, &mut rng) {
                return Ok(start);
            }
        }
        let c = &self.config.sim;
        Err(ResetError::NoStart {
            seed,
            tries: HOME_TRIES,
            min: c.min_start_distance,
            max: c.max_start_distance,
        })
    }

    /// Starts an episode in home `home` (any split), on `floor` or a drawn one; the goal class
    /// and start are drawn from `seed`.
    pub fn reset_home(
        &mut self,
        home: u64,
        floor: Option<u32>,
        seed: u64,
    ) -> Result<EpisodeStart, ResetError> {
        let mut rng = SplitMix64::new(seed ^ 0x00E9_150D_E000);
        self.reset_in(home, floor, &mut rng).ok_or_else(|| {
            let c = &self.config.sim;
            ResetError::NoStart {
                seed,
                tries: 1,
                min: c.min_start_distance,
                max: c.max_start_distance,
            }
        })
    }

    fn reset_in(
        &mut self,
        home: u64,
        floor: Option<u32>,
        rng: &mut SplitMix64,
    ) -> Option<EpisodeStart> {
        let floors = generate_home(home, &self.config.home).floors.len() as u64;
        let floor = floor.unwrap_or_else(|| rng.below(floors) as u32);
        let sim = self.floor_sim(home, floor)?;
        let mut classes = sim.floor.goal_classes();
        // A random order of the classes present.
        for i in (1..classes.len()).rev() {
            classes.swap(i, rng.below(i as u64 + 1) as usize);
        }
        let (min, max) = (
            self.config.sim.min_start_distance,
            self.config.sim.max_start_distance,
        );
        let grid = &sim.nav.grid;
        for class in classes {
            let field = sim.nav.field(&sim.floor, class);
            for _ in 0..START_TRIES {
                let i = rng.below(grid.navigable.len() as u64) as usize;
                let d = field.distance[i];
                if !grid.navigable[i] || !d.is_finite() || d < min || d > max {
                    continue;
                }
                let c = grid.center(i % grid.width, i / grid.width);
                if sim.world.collides_at(c[0], c[1]) {
                    continue;
                }
                let yaw = wrap_angle((rng.unit_f32() * 2.0 - 1.0) * std::f32::consts::PI);
                let pose = Pose2 {
                    x: c[0],
                    y: c[1],
                    yaw,
                };
                let goals = sim
                    .floor
                    .objects
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| o.kind.goal_class() == Some(class))
                    .map(|(i, _)| i)
                    .collect();
                let start = EpisodeStart {
                    home,
                    floor,
                    goal_class: class,
                    pose,
                    start_distance: d,
                };
                let obs = self.sense(&sim, pose, [0.0; 2], false, class, d);
                self.episode = Some(Episode {
                    sim,
                    field,
                    goals,
                    start,
                    obs,
                    steps: 0,
                    path_length: 0.0,
                    done: false,
                    last: None,
                });
                return Some(start);
            }
        }
        None
    }

    fn sense(
        &self,
        sim: &FloorSim,
        pose: Pose2,
        prev_action: [f32; 2],
        collided: bool,
        goal_class: u32,
        distance: f32,
    ) -> Observation {
        let mut lidar = vec![[0.0; 3]; LIDAR_RAYS];
        sim.world.lidar(pose, &mut lidar);
        Observation {
            pose,
            lidar,
            prev_action,
            collided,
            goal_class,
            distance,
        }
    }

    /// The current observation (`None` before the first reset).
    pub fn observation(&self) -> Option<&Observation> {
        self.episode.as_ref().map(|e| &e.obs)
    }

    /// What the current episode started with.
    pub fn start(&self) -> Option<EpisodeStart> {
        self.episode.as_ref().map(|e| e.start)
    }

    /// Metres driven in the current episode.
    pub fn path_length(&self) -> f32 {
        self.episode.as_ref().map_or(0.0, |e| e.path_length)
    }

    /// Geodesic distance from `p` to the current goal's success region (what the reward uses).
    pub fn distance_at(&self, p: [f32; 2]) -> Option<f32> {
        let e = self.episode.as_ref()?;
        geodesic(&e.field, &e.sim, p)
    }

    /// The navigation grid of the current floor.
    pub fn nav_grid(&self) -> Option<&crate::home::NavGrid> {
        self.episode.as_ref().map(|e| &e.sim.nav.grid)
    }

    /// Centre (x, y) of the nearest goal object the camera sees now (anywhere in its field of
    /// view, unoccluded), if any.
    pub fn goal_in_view(&self) -> Option<[f32; 2]> {
        let e = self.episode.as_ref()?;
        let pose = e.obs.pose;
        e.goals
            .iter()
            .filter(|&&g| {
                e.sim
                    .world
                    .object_visible(&e.sim.floor, g, pose, CAMERA_FOV / 2.0)
            })
            .map(|&g| e.sim.floor.objects[g].footprint().center())
            .min_by(|a, b| {
                let d = |c: &[f32; 2]| (c[0] - pose.x).hypot(c[1] - pose.y);
                d(a).total_cmp(&d(b))
            })
    }

    /// The current floor and its physical world.
    pub fn floor_and_world(&self) -> Option<(&Floor, &World)> {
        self.episode.as_ref().map(|e| (&e.sim.floor, &e.sim.world))
    }

    /// Whether the robot's centre may stand at `p` on the current floor (the navigation grid:
    /// free space eroded by the robot's radius).
    pub fn is_navigable(&self, p: [f32; 2]) -> bool {
        self.episode
            .as_ref()
            .is_some_and(|e| e.sim.nav.grid.is_navigable(p))
    }

    /// Centres of the current goal's objects (x, y, z).
    pub fn goal_centers(&self) -> Vec<[f32; 3]> {
        let Some(e) = self.episode.as_ref() else {
            return Vec::new();
        };
        e.goals
            .iter()
            .map(|&g| {
                let o = &e.sim.floor.objects[g];
                [
                    (o.min[0] + o.max[0]) / 2.0,
                    (o.min[1] + o.max[1]) / 2.0,
                    (o.min[2] + o.max[2]) / 2.0,
                ]
            })
            .collect()
    }

    /// Whether an episode is running (reset and not yet ended).
    pub fn running(&self) -> bool {
        self.episode.as_ref().is_some_and(|e| !e.done)
    }

    /// Applies `action`; `None` if no episode is running.
    pub fn step(&mut self, action: [f32; 2]) -> Option<StepInfo> {
        let max_steps = match self.mode {
            EpisodeMode::Collect => self.config.sim.collect_steps,
            EpisodeMode::Eval => self.config.sim.eval_steps,
        };
        let e = self.episode.as_mut().filter(|e| !e.done)?;
        let sim = Arc::clone(&e.sim);
        let action = sim.world.clip_action(action);
        let out = sim.world.step(e.obs.pose, action);
        let p = [out.pose.x, out.pose.y];
        let before = e.obs.distance;
        let after = geodesic(&e.field, &sim, p).unwrap_or(before);
        let half = (SUCCESS_IMAGE_FRACTION * (CAMERA_FOV / 2.0).tan()).atan();
        // Near: inside the success region of the distance field (within 1 m of a goal's box on
        // the navigation grid, no wall between); then the goal must be in view.
        let near = after <= 0.0;
        let goal = e.obs.goal_class;
        // Copied only when near (an empty Vec does not allocate): `mask_success` borrows `self`.
        let goals = if near { e.goals.clone() } else { Vec::new() };
        let geometric = || {
            goals
                .iter()
                .any(|&g| sim.world.object_visible(&sim.floor, g, out.pose, half))
        };
        // The geometric test runs only when it decides: camera off, or the render failed.
        let success = near
            && match self.camera.is_some() {
                true => match self.mask_success(out.pose, goal) {
                    Ok(seen) => seen,
                    Err(e) => {
                        eprintln!(
                            "sim: rendering for the success test failed ({e}); using geometric visibility"
                        );
                        geometric()
                    }
                },
                false => geometric(),
            };
        let e = self.episode.as_mut()?;
        let parts = RewardParts::new(out.collided, before, after, success);
        let info = StepInfo {
            step: e.steps,
            pose: out.pose,
            action,
            reward: parts.total(),
            reward_parts: parts,
            collision: out.collided,
            distance: after,
            success,
            truncated: !success && e.steps + 1 >= max_steps,
        };
        e.steps += 1;
        e.path_length += out.travelled;
        e.done = info.done();
        let goal = e.obs.goal_class;
        let next = self.sense(&sim, out.pose, action, out.collided, goal, after);
        let e = self.episode.as_mut()?;
        let before_obs = std::mem::replace(&mut e.obs, next);
        e.last = Some((before_obs, info));
        Some(info)
    }

    /// Writes the frame of the last step into a frame buffer (the loaned sample): the
    /// observation the action was chosen on, the action, its reward and flags. Images stay
    /// zero unless the camera is on ([`Env::enable_camera`]). False if no step was taken yet.
    pub fn write_frame(
        &mut self,
        collector_id: u32,
        episode_id: u64,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> Result<bool, RenderError> {
        let Some((pose, goal)) = self
            .episode
            .as_ref()
            .and_then(|e| e.last.as_ref())
            .map(|(obs, _)| (obs.pose, obs.goal_class))
        else {
            return Ok(false);
        };
        body.fill(0);
        self.render_view(pose, goal, body)?;
        Ok(self.finish_frame(collector_id, episode_id, header, body))
    }

    /// Writes the current observation (the one the next action will be chosen on) as a frame
    /// would carry it: images (camera on), LiDAR, and in the header the goal, the previous
    /// action and the bump flag. For a policy that reads frames. False if no episode runs.
    pub fn observation_frame(
        &mut self,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> Result<bool, RenderError> {
        let Some((pose, goal)) = self
            .episode
            .as_ref()
            .map(|e| (e.obs.pose, e.obs.goal_class))
        else {
            return Ok(false);
        };
        body.fill(0);
        self.render_view(pose, goal, body)?;
        let Some(e) = self.episode.as_ref() else {
            return Ok(false);
        };
        *header = observation_header(&self.config.layout, &e.obs, body);
        Ok(true)
    }

    /// Writes everything of the last step's frame but the images, which `body` already holds
    /// (rendered from [`Env::frame_view`] into a zeroed body, e.g. as one view of a batch):
    /// the LiDAR scan, the header and the checksum. False if no step was taken yet.
    pub fn finish_frame(
        &self,
        collector_id: u32,
        episode_id: u64,
        header: &mut FrameHeader,
        body: &mut [u8],
    ) -> bool {
        let Some((obs, info)) = self.episode.as_ref().and_then(|e| e.last.as_ref()) else {
            return false;
        };
        let mut h = observation_header(&self.config.layout, obs, body);
        h.collector_id = collector_id;
        h.episode_id = episode_id;
        h.step = info.step;
        h.action = info.action;
        h.reward = info.reward;
        if info.step == 0 {
            h.flags |= FrameFlags::EPISODE_START;
        }
        if info.collision {
            h.flags |= FrameFlags::COLLISION;
        }
        if info.success {
            h.flags |= FrameFlags::SUCCESS | FrameFlags::TERMINAL;
        } else if info.truncated {
            h.flags |= FrameFlags::TRUNCATED;
        }
        h.body_checksum = body_checksum(body);
        *header = h;
        true
    }
}

/// The renderer, also when another environment of the batch panicked while holding it (the
/// renderer keeps no state between renders that a panic could leave half-changed).
fn lock(renderer: &Mutex<Renderer>) -> MutexGuard<'_, Renderer> {
    renderer
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Writes what `obs` holds besides the images into a frame: its LiDAR scan into `body`, and
/// the returned header's goal, previous action, distance, pose and bump flag.
fn observation_header(layout: &FrameLayout, obs: &Observation, body: &mut [u8]) -> FrameHeader {
    if let Some(lidar) = layout.body_mut(body).lidar_mut() {
        lidar.copy_from_slice(&obs.lidar);
    }
    let mut h = FrameHeader::new(layout);
    h.goal_class = obs.goal_class;
    h.prev_action = obs.prev_action;
    h.geodesic = obs.distance;
    h.pose = [obs.pose.x, obs.pose.y, obs.pose.yaw];
    if obs.collided {
        h.flags |= FrameFlags::BUMPED;
    }
    h
}

/// Geodesic distance at `p`: the field at its cell, or, next to walls where cells are not
/// navigable, the best nearby cell plus the straight distance to it.
fn geodesic(field: &DistanceField, sim: &FloorSim, p: [f32; 2]) -> Option<f32> {
    if let Some(d) = field.at(p) {
        return Some(d);
    }
    let grid = &sim.nav.grid;
    let (cx, cy) = grid.cell_of(p)?;
    let r = 6isize;
    let mut best: Option<f32> = None;
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (cx as isize + dx, cy as isize + dy);
            if x < 0 || y < 0 || x as usize >= grid.width || y as usize >= grid.height {
                continue;
            }
            let d = field.distance[y as usize * grid.width + x as usize];
            if d.is_finite() {
                let c = grid.center(x as usize, y as usize);
                let total = d + ((c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2)).sqrt();
                best = Some(best.map_or(total, |b: f32| b.min(total)));
            }
        }
    }
    best
}
