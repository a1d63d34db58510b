//! The navigation environment: episodes in generated homes, the paper's reward and success;
//! its camera and its frame writer live in `env/`.

mod camera;
mod frame;

use std::sync::Arc;

use sacnav_shared::{Config, FrameLayout, LIDAR_RAYS, SplitMix64};

use crate::home::{DistanceField, Floor, FloorNav, ShortestPath, Split, generate_home};
use crate::observation::{EpisodeMode, EpisodeStart, Observation, ResetError, StepInfo};
use crate::reward::RewardParts;
use crate::world::{CAMERA_FOV, Pose2, World, wrap_angle};
use camera::Camera;

/// Homes (floors) kept ready, with their physics and navigation data.
const CACHED_FLOORS: usize = 8;
/// Fraction of the image width, centred, in which the goal must appear for success.
const SUCCESS_IMAGE_FRACTION: f32 = 0.2;

/// Half-angle, horizontally from the optical axis, of the central [`SUCCESS_IMAGE_FRACTION`]
/// of the image width.
fn success_half_angle() -> f32 {
    (SUCCESS_IMAGE_FRACTION * (CAMERA_FOV / 2.0).tan()).atan()
}

/// Random cells tried per goal class when drawing a start.
const START_TRIES: usize = 400;
/// Homes tried before `reset` gives up.
const HOME_TRIES: usize = 16;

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

    /// The any-angle shortest path from the current episode's start to its goal's success
    /// region (what SPL divides by), if the start is on the navigation grid.
    pub fn shortest_path(&self) -> Option<ShortestPath> {
        let e = self.episode.as_ref()?;
        let p = e.start.pose;
        ShortestPath::search(&e.sim.nav.grid, &e.field, [p.x, p.y])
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
        // One rule decides success for every policy, camera on or off: inside the success
        // region of the distance field (within 1 m of a goal's box on the navigation grid, no
        // wall between), and some goal object geometrically visible in the central 20 % of the
        // image width, unoccluded. The camera's pictures never decide it.
        let success = after <= 0.0
            && e.goals.iter().any(|&g| {
                sim.world
                    .object_visible(&sim.floor, g, out.pose, success_half_angle())
            });
        let e = self.episode.as_mut()?;
        let parts = RewardParts::new(&self.config.sim, out.collided, before, after, success);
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
