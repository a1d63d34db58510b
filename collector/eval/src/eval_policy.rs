//! Evaluation policies: the scripted baselines (with the paper's drive-to-the-goal-once-seen
//! rule), the oracle and topological graph traversal.

use std::collections::HashMap;

use sacnav_shared::{Modality, SimConfig, SplitMix64};

use sacnav_sim::home::{DistanceField, NavGrid};
use sacnav_sim::{Env, Policy, RandomPolicy, RoombaPolicy, wrap_angle};

/// A policy that may use privileged state of the environment (the oracle and TGT know the
/// floor plan; every baseline can tell when the goal is in view).
pub trait EvalPolicy {
    /// Called at the start of every episode.
    fn begin(&mut self, env: &mut Env);
    /// The twist for the current step.
    fn act(&mut self, env: &mut Env) -> [f32; 2];
}

/// Turns towards `target`, driving when roughly facing it.
fn steer(env: &Env, target: [f32; 2], config: &SimConfig, drive: bool) -> [f32; 2] {
    let Some(obs) = env.observation() else {
        return [0.0; 2];
    };
    let p = obs.pose;
    let err = wrap_angle((target[1] - p.y).atan2(target[0] - p.x) - p.yaw);
    let w = (err / config.control_period_s).clamp(-config.max_angular, config.max_angular);
    let v = if drive && err.abs() < 0.25 {
        config.max_linear.min(0.4)
    } else {
        0.0
    };
    [v, w]
}

/// Drives straight at the goal once it is in view; otherwise lets `inner` act.
#[derive(Debug)]
pub struct BeelineWhenSeen<P> {
    inner: P,
    config: SimConfig,
}

impl<P: Policy> BeelineWhenSeen<P> {
    /// Wraps `inner`.
    pub fn new(inner: P, config: &SimConfig) -> Self {
        Self {
            inner,
            config: config.clone(),
        }
    }
}

impl<P: Policy> EvalPolicy for BeelineWhenSeen<P> {
    fn begin(&mut self, _env: &mut Env) {}

    fn act(&mut self, env: &mut Env) -> [f32; 2] {
        // Straight at the goal once seen; a collision on the way hands control back to the
        // exploration for a step (so it can turn away instead of pushing forever).
        let blocked = env.observation().is_some_and(|o| o.collided);
        if let Some(goal) = env.goal_in_view().filter(|_| !blocked) {
            let near = env.observation().is_some_and(|o| o.distance <= 0.0);
            return steer(env, goal, &self.config, !near);
        }
        match env.observation() {
            Some(obs) => self.inner.act(obs),
            None => [0.0; 2],
        }
    }
}

/// Greedy descent of a distance field: the heading (of 24) whose point 0.3 m ahead has the
/// lowest value, with the way there navigable.
fn descend(env: &Env, distance: impl Fn([f32; 2]) -> Option<f32>) -> Option<[f32; 2]> {
    let obs = env.observation()?;
    let p = obs.pose;
    let mut best: Option<(f32, [f32; 2])> = None;
    for k in 0..24 {
        let a = k as f32 * std::f32::consts::TAU / 24.0;
        let (c, s) = (a.cos(), a.sin());
        if ![0.1f32, 0.2, 0.3, 0.45]
            .iter()
            .all(|&r| env.is_navigable([p.x + r * c, p.y + r * s]))
        {
            continue;
        }
        let q = [p.x + 0.3 * c, p.y + 0.3 * s];
        if let Some(d) = distance(q)
            && best.is_none_or(|(bd, _)| d < bd)
        {
            best = Some((d, q));
        }
    }
    best.map(|(_, q)| q)
}

/// Follows the geodesic shortest path to the goal, then faces it: the upper bound.
#[derive(Debug)]
pub struct OraclePolicy {
    config: SimConfig,
}

impl OraclePolicy {
    /// An oracle for `config`'s limits.
    pub fn new(config: &SimConfig) -> Self {
        Self {
            config: config.clone(),
        }
    }
}

impl EvalPolicy for OraclePolicy {
    fn begin(&mut self, _env: &mut Env) {}

    fn act(&mut self, env: &mut Env) -> [f32; 2] {
        let Some(obs) = env.observation() else {
            return [0.0; 2];
        };
        if obs.distance <= 0.0 {
            let p = obs.pose;
            let nearest = env.goal_centers().into_iter().min_by(|a, b| {
                (a[0] - p.x)
                    .hypot(a[1] - p.y)
                    .total_cmp(&(b[0] - p.x).hypot(b[1] - p.y))
            });
            return nearest.map_or([0.0, self.config.max_angular], |g| {
                steer(env, [g[0], g[1]], &self.config, false)
            });
        }
        match descend(env, |q| env.distance_at(q)) {
            Some(q) => steer(env, q, &self.config, true),
            None => [0.0, self.config.max_angular],
        }
    }
}

/// Topological graph traversal: a depth-first traversal of the floor plan's skeleton (rooms
/// joined through their doors), visiting each room's centre and returning through the door it
/// came by, along collision-free grid paths; it drives to the goal once it sees it.
#[derive(Debug)]
pub struct TgtPolicy {
    config: SimConfig,
    /// Points to pass, snapped to navigable cells, and whether to look around there.
    waypoints: Vec<([f32; 2], bool)>,
    next: usize,
    spin: u32,
    fields: HashMap<usize, DistanceField>,
}

impl TgtPolicy {
    /// A TGT policy for `config`'s limits.
    pub fn new(config: &SimConfig) -> Self {
        Self {
            config: config.clone(),
            waypoints: Vec::new(),
            next: 0,
            spin: 0,
            fields: HashMap::new(),
        }
    }
}

/// The navigable cell nearest `p`.
fn nearest_navigable(grid: &NavGrid, p: [f32; 2]) -> Option<usize> {
    let mut best: Option<(f32, usize)> = None;
    for (i, &nav) in grid.navigable.iter().enumerate() {
        if nav {
            let c = grid.center(i % grid.width, i / grid.width);
            let d = (c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
    }
    best.map(|(_, i)| i)
}

impl EvalPolicy for TgtPolicy {
    fn begin(&mut self, env: &mut Env) {
        self.waypoints.clear();
        self.next = 0;
        self.spin = 0;
        self.fields.clear();
        let (Some((floor, _)), Some(obs)) = (env.floor_and_world(), env.observation()) else {
            return;
        };
        let Some(start) = floor.room_at([obs.pose.x, obs.pose.y]) else {
            return;
        };
        let passable: Vec<_> = floor
            .doors
            .iter()
            .filter(|d| env.is_navigable(d.center))
            .collect();
        let mut seen = vec![false; floor.rooms.len()];
        // Depth-first traversal; a room's exits in door order.
        fn visit(
            room: usize,
            floor: &sacnav_sim::home::Floor,
            doors: &[&sacnav_sim::home::Door],
            seen: &mut [bool],
            out: &mut Vec<([f32; 2], bool)>,
        ) {
            seen[room] = true;
            // First arrival in a room: look around from its centre.
            out.push((floor.rooms[room].rect.center(), true));
            for d in doors {
                let other = if d.rooms[0] == room {
                    d.rooms[1]
                } else if d.rooms[1] == room {
                    d.rooms[0]
                } else {
                    continue;
                };
                if !seen[other] {
                    out.push((d.center, false));
                    visit(other, floor, doors, seen, out);
                    out.push((d.center, false));
                    out.push((floor.rooms[room].rect.center(), false));
                }
            }
        }
        visit(start, floor, &passable, &mut seen, &mut self.waypoints);
        // Aim at reachable points: a room's centre may hold furniture.
        if let Some(grid) = env.nav_grid() {
            for (w, _) in &mut self.waypoints {
                if let Some(i) = nearest_navigable(grid, *w) {
                    *w = grid.center(i % grid.width, i / grid.width);
                }
            }
        }
    }

    fn act(&mut self, env: &mut Env) -> [f32; 2] {
        let Some(obs) = env.observation() else {
            return [0.0; 2];
        };
        if let Some(goal) = env.goal_in_view().filter(|_| !obs.collided) {
            return steer(env, goal, &self.config, obs.distance > 0.0);
        }
        let Some(grid) = env.nav_grid() else {
            return [0.0; 2];
        };
        if self.spin > 0 {
            self.spin -= 1;
            return [0.0, self.config.max_angular];
        }
        let p = [obs.pose.x, obs.pose.y];
        while let Some(&(w, look)) = self.waypoints.get(self.next) {
            if (w[0] - p[0]).hypot(w[1] - p[1]) > 0.35 {
                break;
            }
            self.next += 1;
            if look {
                // One full turn in place.
                let per_step = (self.config.max_angular * self.config.control_period_s).max(1e-3);
                self.spin = (std::f32::consts::TAU / per_step).ceil() as u32;
                return [0.0, self.config.max_angular];
            }
        }
        let Some(&(w, _)) = self.waypoints.get(self.next) else {
            // Traversal done without seeing the goal: look around.
            return [0.0, self.config.max_angular];
        };
        let field = self.fields.entry(self.next).or_insert_with(|| {
            let sources = nearest_navigable(grid, w)
                .map(|i| vec![i])
                .unwrap_or_default();
            DistanceField::from_sources(grid, u32::MAX, &sources)
        });
        match descend(env, |q| field.at(q)) {
            Some(q) => steer(env, q, &self.config, true),
            None => {
                // Unreachable waypoint: skip it.
                self.next += 1;
                [0.0, self.config.max_angular]
            }
        }
    }
}

/// The random baseline (uniform twists, drives to the goal once seen).
pub fn random_baseline(seed: u64, config: &SimConfig) -> BeelineWhenSeen<RandomPolicy> {
    BeelineWhenSeen::new(RandomPolicy::new(seed, config), config)
}

/// The Roomba baseline (drives to the goal once seen).
pub fn roomba_baseline(seed: u64, config: &SimConfig) -> BeelineWhenSeen<RoombaPolicy> {
    BeelineWhenSeen::new(RoombaPolicy::new(seed, config), config)
}

/// A generator for per-episode seeds of the stochastic baselines.
pub fn policy_seed(episode_seed: u64) -> u64 {
    SplitMix64::new(episode_seed ^ 0x0B5E_55ED).next_u64()
}

/// Why the learned policy could not act on an observation.
#[derive(Debug, thiserror::Error)]
enum LearnedActError {
    /// The observation could not be rendered.
    #[error(transparent)]
    Render(#[from] sacnav_sim::render::RenderError),
    /// The network refused it.
    #[error(transparent)]
    Policy(#[from] sacnav_policy::NavPolicyError),
}

/// The learned policy: the actor of a learner checkpoint, acting on the rendered frame of each
/// observation with its mean action, its LSTM state carried through the episode.
#[derive(Debug)]
pub struct LearnedPolicy {
    policy: sacnav_policy::FramePolicy,
    /// Body ranges zeroed in every frame the network reads (an ablation).
    blanked: Vec<std::ops::Range<usize>>,
    failed: bool,
}

impl LearnedPolicy {
    /// The network of `config`'s `[learner]` table with the weights `record`.
    pub fn new(
        record: &[u8],
        config: &sacnav_shared::Config,
        seed: u64,
    ) -> Result<Self, sacnav_policy::FramePolicyError> {
        let spec = sacnav_policy::NavNetSpec::from_config(config);
        let mut policy = sacnav_policy::FramePolicy::new(&spec, config, seed)?;
        policy.policy_mut().load(record, 1)?;
        policy.policy_mut().set_deterministic(true);
        Ok(Self {
            policy,
            blanked: Vec::new(),
            failed: false,
        })
    }

    /// The same policy reading frames of `layout` with `modalities` zeroed (black RGB, depth 0
    /// "nothing hit", an empty goal mask, LiDAR points at the robot): what it does without them.
    pub fn blanking(
        mut self,
        layout: &sacnav_shared::FrameLayout,
        modalities: &[Modality],
    ) -> Self {
        self.blanked = modalities.iter().filter_map(|&m| layout.range(m)).collect();
        self
    }
}

impl EvalPolicy for LearnedPolicy {
    fn begin(&mut self, _env: &mut Env) {
        self.policy.policy_mut().reset();
    }

    fn act(&mut self, env: &mut Env) -> [f32; 2] {
        let blanked = &self.blanked;
        match self.policy.act_with(|h, b| {
            let observed = env.observation_frame(h, b)?;
            for r in blanked {
                b[r.clone()].fill(0);
            }
            Ok::<_, LearnedActError>(observed)
        }) {
            Ok(Some(action)) => action,
            Ok(None) => [0.0; 2],
            Err(e) => {
                if !self.failed {
                    tracing::warn!("the learned policy cannot act ({e}); it stands still");
                    self.failed = true;
                }
                [0.0; 2]
            }
        }
    }
}
