//! `NavCore`: the simulator's environments behind the Python `NavVectorEnv`, their
//! observations kept in buffers of their own that NumPy arrays view without copying.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sacnav_shared::{Config, FrameFlags, FrameHeader, FrameLayout, LIDAR_RAYS, Modality};
use sacnav_sim::home::Split;
use sacnav_sim::render::{Renderer, View};
use sacnav_sim::{Env, EpisodeMode, EpisodeStart};

use crate::array_view::array_over;
use crate::config_arg::load_config;
use crate::nav_lane::{EpisodeEnd, EpisodeStream, NavLane};
use crate::py_errors::{ClosedError, sacnav_err};
use crate::py_frame_publisher::FramePublisher;

/// Most environments one core steps (the renderer's tiles).
const MAX_ENVS: usize = 64;

/// The environments of one `NavVectorEnv`, stepped together and rendered in one pass, as a
/// Rust collector's are. Environment `k` is collector `collector_id + k`; its observation
/// (images and LiDAR at their frame-layout offsets) lives in row `k` of one buffer, which the
/// arrays of [`NavCore::arrays`] view, so an observation is rendered once and never copied.
#[pyclass(module = "sacnav._sacnav", unsendable)]
pub struct NavCore {
    config: Config,
    layout: FrameLayout,
    split: Split,
    lanes: Vec<NavLane>,
    renderer: Option<Arc<Mutex<Renderer>>>,
    /// `lanes × body_bytes` bytes (as u64 for alignment): each lane's observation body.
    bodies: Vec<u64>,
    /// Each lane's observation header (goal, previous action, bump flag, pose, distance).
    headers: Vec<FrameHeader>,
    goal: Vec<i64>,
    bumped: Vec<i64>,
    prev_action: Vec<f32>,
    views: Vec<View>,
    closed: bool,
}

impl std::fmt::Debug for NavCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NavCore")
            .field("envs", &self.lanes.len())
            .field("split", &self.split)
            .field("layout", &self.layout.describe())
            .field("closed", &self.closed)
            .finish()
    }
}

impl NavCore {
    fn body_bytes(&self) -> usize {
        self.layout.body_bytes()
    }

    fn check_open(&self) -> PyResult<()> {
        if self.closed {
            return Err(ClosedError::new_err(
                "this NavVectorEnv was closed; make a new one",
            ));
        }
        Ok(())
    }

    /// Renders every lane's current observation into its body and writes its header and the
    /// small arrays.
    fn sense_all(&mut self) -> PyResult<()> {
        let bb = self.layout.body_bytes();
        let bodies: &mut [u8] = bytemuck::cast_slice_mut(&mut self.bodies);
        bodies.fill(0);
        if let Some(renderer) = &self.renderer {
            self.views.clear();
            for lane in &mut self.lanes {
                if let Some(v) = lane.env.observation_view() {
                    self.views.push(v);
                }
            }
            if self.views.len() != self.lanes.len() {
                return Err(sacnav_err(&std::io::Error::other(
                    "an environment has no episode to observe",
                )));
            }
            let mut targets: Vec<&mut [u8]> = bodies.chunks_exact_mut(bb).collect();
            lock(renderer)
                .render_batch(&self.views, &self.layout, &mut targets)
                .map_err(|e| sacnav_err(&e))?;
        }
        for (k, (lane, body)) in self
            .lanes
            .iter()
            .zip(bodies.chunks_exact_mut(bb))
            .enumerate()
        {
            lane.env.finish_observation(&mut self.headers[k], body);
            let h = &self.headers[k];
            self.goal[k] = i64::from(h.goal_class);
            self.bumped[k] = i64::from(h.has(FrameFlags::BUMPED));
            self.prev_action[2 * k..2 * k + 2].copy_from_slice(&h.prev_action);
        }
        Ok(())
    }

    /// The actions of a step as `lanes × 2` finite floats, or the exception that names what
    /// is wrong with them.
    fn read_actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; 2]>> {
        let n = self.lanes.len();
        let values: Vec<f32> = if let Ok(a) = actions.cast::<PyArrayDyn<f32>>() {
            check_shape(a.shape(), n)?;
            a.readonly().as_array().iter().copied().collect()
        } else if let Ok(a) = actions.cast::<PyArrayDyn<f64>>() {
            check_shape(a.shape(), n)?;
            a.readonly().as_array().iter().map(|&v| v as f32).collect()
        } else {
            let what = match actions.getattr("dtype") {
                Ok(dtype) => format!("an array of dtype {dtype}"),
                Err(_) => format!("a {}", actions.get_type().name()?),
            };
            return Err(PyTypeError::new_err(format!(
                "actions must be a float32 or float64 NumPy array of shape ({n}, 2), got {what}"
            )));
        };
        let mut out = Vec::with_capacity(n);
        for (k, pair) in values.chunks_exact(2).enumerate() {
            if !pair.iter().all(|v| v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "actions[{k}] = [{}, {}] is not finite",
                    pair[0], pair[1]
                )));
            }
            out.push([pair[0], pair[1]]);
        }
        Ok(out)
    }
}

fn check_shape(shape: &[usize], n: usize) -> PyResult<()> {
    if shape != [n, 2] {
        return Err(PyValueError::new_err(format!(
            "actions must have shape ({n}, 2) (one (linear, angular) pair per environment), got {shape:?}"
        )));
    }
    Ok(())
}

fn lock(renderer: &Mutex<Renderer>) -> MutexGuard<'_, Renderer> {
    renderer.lock().unwrap_or_else(PoisonError::into_inner)
}

fn split_of(name: &str) -> PyResult<Split> {
    match name {
        "train" => Ok(Split::Train),
        "validation" => Ok(Split::Validation),
        "test" => Ok(Split::Test),
        other => Err(PyValueError::new_err(format!(
            "split must be \"train\", \"validation\" or \"test\", got {other:?}"
        ))),
    }
}

fn start_dict<'py>(
    py: Python<'py>,
    start: &EpisodeStart,
    episode_id: u64,
    index: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("home", start.home)?;
    d.set_item("floor", start.floor)?;
    d.set_item("goal", start.goal_class)?;
    d.set_item(
        "goal_name",
        sacnav_shared::GOAL_CLASSES[start.goal_class as usize % sacnav_shared::GOAL_CLASSES.len()],
    )?;
    d.set_item("start_distance", start.start_distance)?;
    d.set_item("episode_id", episode_id)?;
    d.set_item("episode_index", index.map_or(-1, |i| i as i64))?;
    Ok(d)
}

fn end_dict<'py>(py: Python<'py>, end: &EpisodeEnd) -> PyResult<Bound<'py, PyDict>> {
    let d = start_dict(py, &end.start, end.episode_id, end.set_index)?;
    d.set_item("success", end.success)?;
    d.set_item("spl", end.spl)?;
    d.set_item("distance", end.distance)?;
    d.set_item("collisions", end.collisions)?;
    d.set_item("steps", end.steps)?;
    d.set_item("episode_return", end.episode_return)?;
    d.set_item("path_length", end.path_length)?;
    d.set_item("shortest_path", end.shortest_path)?;
    Ok(d)
}

#[pymethods]
impl NavCore {
    /// `config`: a preset ("default", "easy", "paper") or a TOML file; `collisions` "stuck" or
    /// "slide" overrides its `sim.collision`; `split` "train" (training homes, episodes seeded
    /// as collector `collector_id + k`'s, from episode `seed`) or "validation" / "test" (the
    /// split's fixed episode set, `episodes_per_floor` on each of its 12 floors).
    #[new]
    #[pyo3(signature = (config=None, num_envs=1, split="train", collisions=None, seed=0, collector_id=0, episodes_per_floor=10))]
    fn new(
        config: Option<&str>,
        num_envs: usize,
        split: &str,
        collisions: Option<&str>,
        seed: u64,
        collector_id: u32,
        episodes_per_floor: usize,
    ) -> PyResult<Self> {
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(PyValueError::new_err(format!(
                "num_envs must be within 1..={MAX_ENVS}, got {num_envs}"
            )));
        }
        if collector_id.checked_add(num_envs as u32 - 1).is_none() {
            return Err(PyValueError::new_err(format!(
                "collector_id {collector_id} with num_envs {num_envs} overflows the collector ids"
            )));
        }
        let split = split_of(split)?;
        let config = load_config(config, collisions)?;
        let layout = config.layout.clone();
        let (stream, mode) = match split {
            Split::Train => (EpisodeStream::Train, EpisodeMode::Collect),
            held_out => {
                if episodes_per_floor == 0 {
                    return Err(PyValueError::new_err(
                        "episodes_per_floor must be at least 1",
                    ));
                }
                let specs = sacnav_sim::episode_set(held_out, episodes_per_floor, &config.home);
                (EpisodeStream::HeldOut(Arc::new(specs)), EpisodeMode::Eval)
            }
        };
        let camera = [Modality::Rgb, Modality::Depth, Modality::Mask]
            .iter()
            .any(|&m| layout.range(m).is_some());
        let renderer = if camera {
            let (w, h) = layout.image_size();
            let r =
                Renderer::tiled(w as u32, h as u32, num_envs as u32).map_err(|e| sacnav_err(&e))?;
            Some(Arc::new(Mutex::new(r)))
        } else {
            None
        };
        let lanes = (0..num_envs)
            .map(|k| {
                let mut env = Env::new(&config, mode);
                if let Some(r) = &renderer {
                    env.share_camera(Arc::clone(r), k);
                }
                NavLane::new(
                    env,
                    collector_id + k as u32,
                    seed,
                    stream.clone(),
                    k,
                    num_envs,
                )
            })
            .collect();
        Ok(Self {
            bodies: vec![0; num_envs * layout.body_bytes() / 8],
            headers: vec![FrameHeader::new(&layout); num_envs],
            goal: vec![0; num_envs],
            bumped: vec![0; num_envs],
            prev_action: vec![0.0; 2 * num_envs],
            views: Vec::with_capacity(num_envs),
            config,
            layout,
            split,
            lanes,
            renderer,
            closed: false,
        })
    }

    /// Environments stepped together.
    #[getter]
    fn num_envs(&self) -> usize {
        self.lanes.len()
    }

    /// Image (width, height).
    #[getter]
    fn image_size(&self) -> (usize, usize) {
        self.layout.image_size()
    }

    /// The modalities frames carry, in layout order.
    #[getter]
    fn modalities(&self) -> Vec<&'static str> {
        Modality::ALL
            .into_iter()
            .filter(|&m| self.layout.range(m).is_some())
            .map(Modality::name)
            .collect()
    }

    /// (low, high) of the action's linear (m/s) and angular (rad/s) components.
    #[getter]
    fn action_bounds(&self) -> ([f32; 2], [f32; 2]) {
        let [lin, ang] = self.config.sim.action_bounds();
        ([lin.low, ang.low], [lin.high, ang.high])
    }

    /// Steps after which an episode is cut (`sim.collect_steps` on training homes,
    /// `sim.eval_steps` on held-out ones).
    #[getter]
    fn max_steps(&self) -> u32 {
        match self.split {
            Split::Train => self.config.sim.collect_steps,
            _ => self.config.sim.eval_steps,
        }
    }

    /// Episodes in the held-out set (0 on training homes).
    #[getter]
    fn episode_set_len(&self) -> usize {
        match self.lanes.first().map(|l| l.stream()) {
            Some(EpisodeStream::HeldOut(specs)) => specs.len(),
            _ => 0,
        }
    }

    /// The split's name.
    #[getter]
    fn split(&self) -> &'static str {
        self.split.name()
    }

    /// The collision mode: "stuck" or "slide".
    #[getter]
    fn collisions(&self) -> &'static str {
        self.config.sim.collision.name()
    }

    /// The frame layout, as the replay's layout file spells it.
    #[getter]
    fn layout(&self) -> String {
        self.layout.to_string()
    }

    /// The frame layout's hash.
    #[getter]
    fn layout_hash(&self) -> u64 {
        self.layout.hash()
    }

    /// The whole checked config, as TOML.
    #[getter]
    fn config_toml(&self) -> String {
        self.config.to_toml()
    }

    /// The collector id of each environment.
    #[getter]
    fn collector_ids(&self) -> Vec<u32> {
        self.lanes.iter().map(|l| l.collector_id).collect()
    }

    /// Whether `close` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.closed
    }

    /// The observation arrays, views of this core's own buffers (no copy): `rgb` (N, H, W,
    /// 3) uint8, `depth` (N, H, W) float32, `mask` (N, H, W) uint8, `lidar` (N, 222, 3)
    /// float32 (those the layout carries), `goal` (N,) int64, `prev_action` (N, 2) float32,
    /// `bumped` (N,) int64; `pose` (N, 3) float32 (x, y, yaw; not an input of the policy).
    /// Read-only; every `reset` and `step` writes the new observations into them.
    fn arrays<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let owner = slf.as_any();
        let this = slf.borrow();
        let n = this.lanes.len();
        let bb = this.body_bytes();
        let (w, h) = this.layout.image_size();
        let base = this.bodies.as_ptr().cast::<u8>();
        let d = PyDict::new(py);
        // SAFETY (every view below): the buffers are allocated once in `new`, never resized,
        // and dropped only with the core, which each array holds as its base; each view's
        // extent (rows of `bb` bytes, offsets inside the layout's ranges, 4-byte aligned
        // floats since bodies and ranges are 64-byte aligned) stays inside its buffer.
        if let Some(r) = this.layout.range(Modality::Rgb) {
            let a = unsafe {
                array_over::<u8>(
                    owner,
                    base.add(r.start),
                    &[n, h, w, 3],
                    &[bb, w * 3, 3, 1],
                    false,
                )?
            };
            d.set_item("rgb", a)?;
        }
        if let Some(r) = this.layout.range(Modality::Depth) {
            let p = unsafe { base.add(r.start) }.cast::<f32>();
            let a = unsafe { array_over::<f32>(owner, p, &[n, h, w], &[bb / 4, w, 1], false)? };
            d.set_item("depth", a)?;
        }
        if let Some(r) = this.layout.range(Modality::Mask) {
            let p = unsafe { base.add(r.start) };
            let a = unsafe { array_over::<u8>(owner, p, &[n, h, w], &[bb, w, 1], false)? };
            d.set_item("mask", a)?;
        }
        if let Some(r) = this.layout.range(Modality::Lidar) {
            let p = unsafe { base.add(r.start) }.cast::<f32>();
            let a = unsafe {
                array_over::<f32>(owner, p, &[n, LIDAR_RAYS, 3], &[bb / 4, 3, 1], false)?
            };
            d.set_item("lidar", a)?;
        }
        let goal = unsafe { array_over::<i64>(owner, this.goal.as_ptr(), &[n], &[1], false)? };
        d.set_item("goal", goal)?;
        let prev = unsafe {
            array_over::<f32>(owner, this.prev_action.as_ptr(), &[n, 2], &[2, 1], false)?
        };
        d.set_item("prev_action", prev)?;
        let bumped = unsafe { array_over::<i64>(owner, this.bumped.as_ptr(), &[n], &[1], false)? };
        d.set_item("bumped", bumped)?;
        let stride = FrameHeader::SIZE / 4;
        let pose_ptr = this.headers.as_ptr().cast::<u8>();
        let pose = unsafe {
            array_over::<f32>(
                owner,
                pose_ptr.add(std::mem::offset_of!(FrameHeader, pose)).cast(),
                &[n, 3],
                &[stride, 1],
                false,
            )?
        };
        d.set_item("pose", pose)?;
        Ok(d)
    }

    /// Starts a new episode in every environment (training lanes from episode `seed` of
    /// their stream when given, else the next one; held-out lanes at their first episode of
    /// the set) and observes. Returns each environment's start, as a dict.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyList>> {
        self.check_open()?;
        let starts = PyList::empty(py);
        for lane in &mut self.lanes {
            lane.restart(seed);
            let start = lane.begin_episode().map_err(|e| sacnav_err(&e))?;
            starts.append(start_dict(py, &start, lane.episode_id, lane.set_index())?)?;
        }
        self.sense_all()?;
        Ok(starts)
    }

    /// Steps every environment with its row of `actions` ((N, 2) float, linear m/s and
    /// angular rad/s, clipped to the robot's ranges); an environment whose episode ended at
    /// the previous step starts its next one instead (its action is ignored, its reward 0).
    /// With `publisher`, each step taken is published as a frame before the next
    /// observations are rendered. Returns (rewards, terminated, truncated, ends, starts):
    /// `ends` and `starts` list (environment, dict) for episodes that ended or began.
    #[pyo3(signature = (actions, publisher=None))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        mut publisher: Option<PyRefMut<'py, FramePublisher>>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyList>,
        Bound<'py, PyList>,
    )> {
        self.check_open()?;
        let actions = self.read_actions(actions)?;
        if let Some(p) = &publisher {
            p.check_fits(&self.layout, &self.collector_ids())?;
        }
        let n = self.lanes.len();
        let mut rewards = vec![0f32; n];
        let mut terminated = vec![false; n];
        let mut truncated = vec![false; n];
        let ends = PyList::empty(py);
        let starts = PyList::empty(py);
        let bb = self.body_bytes();
        for (k, action) in actions.into_iter().enumerate() {
            let lane = &mut self.lanes[k];
            if lane.needs_reset {
                let start = lane.begin_episode().map_err(|e| sacnav_err(&e))?;
                starts.append((
                    k,
                    start_dict(py, &start, lane.episode_id, lane.set_index())?,
                ))?;
                continue;
            }
            let Some((info, end)) = lane.step(action) else {
                continue;
            };
            if let Some(p) = publisher.as_mut() {
                let bodies: &[u8] = bytemuck::cast_slice(&self.bodies);
                p.publish(
                    py,
                    k,
                    &lane.env,
                    lane.collector_id,
                    lane.episode_id,
                    &bodies[k * bb..(k + 1) * bb],
                )?;
            }
            rewards[k] = info.reward;
            terminated[k] = info.success;
            truncated[k] = info.truncated;
            if let Some(end) = end {
                ends.append((k, end_dict(py, &end)?))?;
            }
        }
        self.sense_all()?;
        Ok((
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            ends,
            starts,
        ))
    }

    /// Frees the environments and the renderer; arrays already handed out stay readable
    /// (they hold the last observations). Any later `reset` or `step` raises `ClosedError`.
    fn close(&mut self) {
        self.closed = true;
        self.lanes.clear();
        self.renderer = None;
    }
}
