//! Several simulated environments stepped together by one collector, their camera views
//! rendered in one pass.

use std::sync::{Arc, Mutex};

use sacnav_shared::{Config, FrameHeader, FrameLayout};

use crate::frame_source::{FrameSource, PolicyKind, SimSource, SourceError};
use crate::learned_lanes::LearnedLanes;
use sacnav_sim::Env;
use sacnav_sim::episode_seed;
use sacnav_sim::render::{RenderError, Renderer, View};

/// `E` simulated environments ("lanes") of one collector process. Lane `k` publishes as
/// collector `first_id + k` on its own service and is seeded exactly like a single-environment
/// collector with that id, so the replay sees `E` ordinary collectors. With the camera on, the
/// lanes share one renderer and their views are drawn as tiles of one target with one readback
/// per step ([`Renderer::render_batch`]), which is what makes batching faster. A learned
/// policy ([`SimBatch::with_learned_policy`]) acts for every lane in one forward pass on the
/// observations rendered in one pass, and those renders are the frames' images.
pub struct SimBatch {
    lanes: Vec<SimSource>,
    learned: Option<Box<LearnedLanes>>,
    renderer: Option<Arc<Mutex<Renderer>>>,
    layout: FrameLayout,
    views: Vec<View>,
    lane_of_view: Vec<usize>,
}

impl std::fmt::Debug for SimBatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimBatch")
            .field("lanes", &self.lanes)
            .field("camera", &self.renderer.is_some())
            .finish()
    }
}

impl SimBatch {
    /// `envs` lanes with collector ids `first_id..first_id + envs`, all starting at episode
    /// `first_episode`, driven by `policy`; `camera` turns on one renderer with a tile per lane.
    pub fn new(
        config: &Config,
        first_id: u32,
        envs: u32,
        first_episode: u64,
        policy: PolicyKind,
        camera: bool,
    ) -> Result<Self, RenderError> {
        let renderer = if camera {
            let (w, h) = config.layout.image_size();
            Some(Arc::new(Mutex::new(Renderer::tiled(
                w as u32,
                h as u32,
                envs.max(1),
            )?)))
        } else {
            None
        };
        let lanes = (0..envs.max(1))
            .map(|k| {
                let lane = SimSource::new(config, first_id + k, first_episode, policy);
                match &renderer {
                    Some(r) => lane.with_shared_camera(Arc::clone(r), k as usize),
                    None => lane,
                }
            })
            .collect();
        Ok(Self {
            lanes,
            learned: None,
            renderer,
            layout: config.layout.clone(),
            views: Vec::new(),
            lane_of_view: Vec::new(),
        })
    }

    /// Makes every lane act with the learner's published weights: one network steps all
    /// lanes (see [`LearnedLanes`]); until the first weights arrive the random policy drives.
    pub fn with_learned_policy(
        mut self,
        run: &sacnav_shared::RunIpc,
        config: &Config,
    ) -> Result<Self, sacnav_shared::WeightsSubscribeError> {
        let first = &self.lanes[0];
        let seed = episode_seed(first.collector_id(), first.episode_id()) ^ 0x1EA2_11ED;
        self.learned = Some(Box::new(LearnedLanes::connect(
            run,
            config,
            first.collector_id(),
            self.lanes.len(),
            seed,
        )?));
        Ok(self)
    }

    /// The version of the learned weights each lane acts with (0: none).
    pub fn policy_versions(&self) -> Vec<u64> {
        let version = self.learned.as_ref().map_or(0, |l| l.version());
        vec![version; self.lanes.len()]
    }

    /// Weight blobs the learned policy refused (0 without one).
    pub fn weights_refused(&self) -> u64 {
        self.learned.as_ref().map_or(0, |l| l.refused())
    }

    /// Number of lanes.
    pub fn len(&self) -> usize {
        self.lanes.len()
    }

    /// Whether there are no lanes (never: a batch has at least one).
    pub fn is_empty(&self) -> bool {
        self.lanes.is_empty()
    }

    /// Lane `k`.
    pub fn lane(&self, k: usize) -> &SimSource {
        &self.lanes[k]
    }

    /// Lane `k`, e.g. to write its frame alone again for a re-send ([`FrameSource::write`]).
    pub fn lane_mut(&mut self, k: usize) -> &mut SimSource {
        &mut self.lanes[k]
    }

    /// Steps every lane once (starting new episodes where one ended) and writes the step's
    /// frames: `bodies[k]` gets lane `k`'s body (images rendered together, in place),
    /// `headers[k]` its header. Both slices hold one entry per lane; the bodies are usually the
    /// loaned samples themselves. A learned policy renders each lane's observation into
    /// `bodies[k]`, reads it there to act, and that render is the frame's image: each step is
    /// rendered once and never copied.
    pub fn step(
        &mut self,
        headers: &mut [FrameHeader],
        bodies: &mut [&mut [u8]],
    ) -> Result<(), SourceError> {
        assert_eq!(bodies.len(), self.lanes.len(), "one body per lane");
        assert_eq!(headers.len(), self.lanes.len(), "one header per lane");
        if !self.act_learned(headers, bodies)? {
            self.render_frames(bodies)?;
        }
        for ((lane, header), body) in self.lanes.iter().zip(headers).zip(bodies.iter_mut()) {
            lane.env()
                .finish_frame(lane.collector_id(), lane.episode_id(), header, body);
        }
        Ok(())
    }

    /// Steps every lane once. With learned weights acting, every lane's observation is
    /// rendered into `bodies` in one pass, finished as a frame in `headers`, and acted on in
    /// one forward pass read from there: then true, and `bodies` hold this step's frame
    /// images. Otherwise the lanes' own policies step and the bodies are left as they are.
    fn act_learned(
        &mut self,
        headers: &mut [FrameHeader],
        bodies: &mut [&mut [u8]],
    ) -> Result<bool, SourceError> {
        let Some(learned) = self.learned.as_mut() else {
            for lane in &mut self.lanes {
                lane.advance()?;
            }
            return Ok(false);
        };
        for (k, lane) in self.lanes.iter_mut().enumerate() {
            if lane.begin_episode_if_ended()? {
                learned.episode_started(k);
            }
        }
        learned.refresh(self.lanes[0].collector_id())?;
        if !learned.is_acting() {
            for lane in &mut self.lanes {
                lane.step_scripted();
            }
            return Ok(false);
        }
        render_lanes(
            &mut self.lanes,
            self.renderer.as_deref(),
            &self.layout,
            (&mut self.views, &mut self.lane_of_view),
            bodies,
            Env::observation_view,
        )?;
        for ((lane, header), body) in self
            .lanes
            .iter()
            .zip(headers.iter_mut())
            .zip(bodies.iter_mut())
        {
            lane.env().finish_observation(header, body);
        }
        let frames: Vec<(&FrameHeader, &[u8])> = headers
            .iter()
            .zip(bodies.iter())
            .map(|(h, b)| (h, &**b))
            .collect();
        let actions = learned.act(&frames)?.unwrap_or_default();
        for (lane, action) in self.lanes.iter_mut().zip(actions) {
            lane.step_with(action);
        }
        Ok(true)
    }

    /// Renders every lane's frame images into `bodies` in one pass.
    fn render_frames(&mut self, bodies: &mut [&mut [u8]]) -> Result<(), RenderError> {
        render_lanes(
            &mut self.lanes,
            self.renderer.as_deref(),
            &self.layout,
            (&mut self.views, &mut self.lane_of_view),
            bodies,
            Env::frame_view,
        )
    }
}

/// Zeroes every `bodies[k]` and renders lane `k`'s `view_of` view into it, all lanes in one
/// pass of `renderer` (none: the camera is off and the bodies stay zero); `scratch` holds the
/// views and the lane of each between calls.
fn render_lanes(
    lanes: &mut [SimSource],
    renderer: Option<&Mutex<Renderer>>,
    layout: &FrameLayout,
    scratch: (&mut Vec<View>, &mut Vec<usize>),
    bodies: &mut [&mut [u8]],
    view_of: fn(&mut Env) -> Option<View>,
) -> Result<(), RenderError> {
    let (views, lane_of_view) = scratch;
    views.clear();
    lane_of_view.clear();
    for (k, (lane, body)) in lanes.iter_mut().zip(bodies.iter_mut()).enumerate() {
        body.fill(0);
        if let Some(view) = view_of(lane.env_mut()) {
            views.push(view);
            lane_of_view.push(k);
        }
    }
    let Some(renderer) = renderer.filter(|_| !views.is_empty()) else {
        return Ok(());
    };
    let mut targets: Vec<&mut [u8]> = Vec::with_capacity(views.len());
    let mut next = lane_of_view.iter().peekable();
    for (k, body) in bodies.iter_mut().enumerate() {
        if next.peek() == Some(&&k) {
            next.next();
            targets.push(&mut **body);
        }
    }
    renderer
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .render_batch(views, layout, &mut targets)
}
