//! One session: an episode in its own environment on a thread of its own, stepped by a
//! policy (watch) or by a person's keys (play).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use sacnav_eval::{
    EpisodeFrame, EpisodeRun, EpisodeSpec, EvalPolicy, EvalPolicyName, VIDEO_VIEW_SIDE, ViewCamera,
    soft_spl, spl,
};
use sacnav_policy::{NavNetSpec, policy_bytes_from_checkpoint};
use sacnav_shared::{Config, GOAL_CLASSES};
use sacnav_sim::{Env, EpisodeMode};
use tokio::sync::oneshot;

use crate::api_error::ApiError;
use crate::episode_state::{EpisodeState, Outcome, SessionMode};
use crate::frame_png::encode_png;
use crate::human_log::{HUMAN_POLICY, HumanEpisode, HumanLog};
use crate::key::Key;

/// Longer side of a person's camera view, pixels: large enough to drive by.
pub const PLAY_VIEW_SIDE: u32 = 320;

/// Who acts in a session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SessionPolicy {
    /// A scripted baseline or the oracle.
    Scripted(EvalPolicyName),
    /// A learner checkpoint's actor: its name in the viewer and its folder.
    Checkpoint {
        /// `checkpoint:PATH`, the path relative to the run directory.
        name: String,
        /// The checkpoint's folder.
        path: PathBuf,
    },
    /// A person, by name.
    Human {
        /// The rater's name.
        rater: String,
    },
}

impl SessionPolicy {
    /// Its name on the page and in reports.
    pub fn name(&self) -> &str {
        match self {
            SessionPolicy::Scripted(p) => p.name(),
            SessionPolicy::Checkpoint { name, .. } => name,
            SessionPolicy::Human { .. } => HUMAN_POLICY,
        }
    }
}

/// What a session is asked to do; each request is answered on its own channel.
#[derive(Debug)]
pub(crate) enum Command {
    /// One step: the policy's (watch, no key) or the key's (play).
    Step {
        key: Option<Key>,
        reply: oneshot::Sender<Result<EpisodeState, ApiError>>,
    },
    /// The current frame as PNG.
    Frame {
        reply: oneshot::Sender<Result<Arc<Vec<u8>>, ApiError>>,
    },
    /// Where it stands.
    State {
        reply: oneshot::Sender<Result<EpisodeState, ApiError>>,
    },
}

/// What a session starts from.
#[derive(Debug, Clone)]
pub(crate) struct SessionSetup {
    pub id: u64,
    pub policy: SessionPolicy,
    pub spec: EpisodeSpec,
    pub config: Arc<Config>,
    pub human: Arc<HumanLog>,
    pub idle: Duration,
}

impl SessionSetup {
    fn mode(&self) -> SessionMode {
        match self.policy {
            SessionPolicy::Human { .. } => SessionMode::Play,
            _ => SessionMode::Watch,
        }
    }
}

/// A session's thread as it starts: where its commands go, the thread, and its first
/// answer (the episode's start, or why it could not start).
pub(crate) struct SpawnedSession {
    pub commands: Sender<Command>,
    pub thread: JoinHandle<()>,
    pub first: oneshot::Receiver<Result<EpisodeState, ApiError>>,
}

/// Starts a session's thread. It ends when its command sender is dropped or no command came
/// for `setup.idle`.
pub(crate) fn spawn_session(setup: SessionSetup) -> std::io::Result<SpawnedSession> {
    let (commands, rx) = std::sync::mpsc::channel();
    let (first_tx, first) = oneshot::channel();
    let thread = std::thread::Builder::new()
        .name(format!("session-{}", setup.id))
        .spawn(move || match Session::start(setup) {
            Ok(mut session) => {
                let _ = first_tx.send(Ok(session.state()));
                session.serve(&rx);
            }
            Err(e) => {
                let _ = first_tx.send(Err(e));
            }
        })?;
    Ok(SpawnedSession {
        commands,
        thread,
        first,
    })
}

struct Session {
    setup: SessionSetup,
    env: Env,
    camera: ViewCamera,
    frames: Option<EpisodeFrame>,
    run: EpisodeRun,
    agent: Option<Box<dyn EvalPolicy>>,
    keys: String,
    /// A person's finished episode that could not be written yet (tried again at every
    /// request).
    unsaved: Option<HumanEpisode>,
    saved: Option<String>,
    png: Option<(u32, Arc<Vec<u8>>)>,
}

impl Session {
    fn start(setup: SessionSetup) -> Result<Self, ApiError> {
        let config = Arc::clone(&setup.config);
        let spec = setup.spec;
        let mut env = Env::new(&config, EpisodeMode::Eval);
        let weights = match &setup.policy {
            SessionPolicy::Checkpoint { path, .. } => {
                env.enable_camera()
                    .map_err(|e| ApiError::internal("starting the policy's camera", &e))?;
                let net = NavNetSpec::from_config(&config);
                let bytes = policy_bytes_from_checkpoint(&net, path).map_err(|e| {
                    ApiError::internal(
                        &format!(
                            "loading {} (the viewer reads it with the run's config)",
                            path.display()
                        ),
                        &e,
                    )
                })?;
                Some(bytes)
            }
            _ => None,
        };
        let run = EpisodeRun::start(&mut env, &spec)
            .map_err(|e| ApiError::internal(&format!("starting episode {}", spec.index), &e))?;
        let no_blank: &[sacnav_shared::Modality] = &[];
        let mut agent = match &setup.policy {
            SessionPolicy::Scripted(p) => Some(p.agent(&spec, &config, None)),
            SessionPolicy::Checkpoint { .. } => Some(EvalPolicyName::Learned.agent(
                &spec,
                &config,
                weights.as_deref().map(|w| (w, no_blank)),
            )),
            SessionPolicy::Human { .. } => None,
        }
        .transpose()
        .map_err(|e| ApiError::internal("making the policy", &e))?;
        if let Some(agent) = agent.as_mut() {
            agent.begin(&mut env);
        }
        let side = match setup.mode() {
            SessionMode::Watch => VIDEO_VIEW_SIDE,
            SessionMode::Play => PLAY_VIEW_SIDE,
        };
        let camera = ViewCamera::new(&config, side)
            .map_err(|e| ApiError::internal("starting the view camera", &e))?;
        let frames = env.floor_and_world().map(|(floor, _)| {
            EpisodeFrame::new(
                floor,
                spec.home,
                camera.size(),
                config.sim.lidar_range,
                config.sim.eval_steps as usize,
            )
        });
        tracing::info!(
            "session {}: {} on episode {} (home {}, floor {})",
            setup.id,
            setup.policy.name(),
            spec.index,
            spec.home,
            spec.floor
        );
        Ok(Self {
            setup,
            env,
            camera,
            frames,
            run,
            agent,
            keys: String::new(),
            unsaved: None,
            saved: None,
            png: None,
        })
    }

    fn serve(&mut self, rx: &Receiver<Command>) {
        loop {
            let command = match rx.recv_timeout(self.setup.idle) {
                Ok(c) => c,
                Err(RecvTimeoutError::Timeout) => {
                    self.closing(&format!("idle for {} s", self.setup.idle.as_secs()));
                    return;
                }
                Err(RecvTimeoutError::Disconnected) => {
                    self.closing("closed");
                    return;
                }
            };
            self.save_pending();
            match command {
                Command::Step { key, reply } => {
                    let _ = reply.send(self.step(key));
                }
                Command::Frame { reply } => {
                    let _ = reply.send(self.frame());
                }
                Command::State { reply } => {
                    let _ = reply.send(self.pending_error().map(|()| self.state()));
                }
            }
        }
    }

    fn closing(&self, why: &str) {
        let spec = &self.setup.spec;
        if self.env.running() && self.setup.mode() == SessionMode::Play {
            tracing::info!(
                "session {} {why}: episode {} left at step {}, not scored (it can be driven again)",
                self.setup.id,
                spec.index,
                self.run.steps()
            );
        } else {
            tracing::info!("session {} {why}", self.setup.id);
        }
        if self.unsaved.is_some() {
            tracing::error!(
                "session {}: episode {} ended but could not be saved",
                self.setup.id,
                spec.index
            );
        }
    }

    fn step(&mut self, key: Option<Key>) -> Result<EpisodeState, ApiError> {
        self.pending_error()?;
        let index = self.setup.spec.index;
        if !self.env.running() {
            let state = self.state();
            return Err(ApiError::Conflict(format!(
                "episode {index} is over ({} after {} steps); start it again or pick another",
                outcome_name(state.outcome),
                state.step
            )));
        }
        let action = match (&mut self.agent, key) {
            (Some(agent), None) => agent.act(&mut self.env),
            (None, Some(key)) => key.action(&self.setup.config.sim),
            (Some(_), Some(_)) => {
                return Err(ApiError::BadRequest(
                    "a watched policy drives itself: step it without a key".into(),
                ));
            }
            (None, None) => {
                return Err(ApiError::BadRequest(
                    "a person drives with a key: w (forward), a (left) or d (right)".into(),
                ));
            }
        };
        if self.run.step(&mut self.env, action).is_none() {
            return Err(ApiError::Conflict(format!("episode {index} is over")));
        }
        if let Some(key) = key {
            self.keys.push_str(key.name());
        }
        if !self.env.running()
            && let SessionPolicy::Human { rater } = &self.setup.policy
        {
            self.unsaved = Some(HumanEpisode {
                rater: rater.clone(),
                finished_unix_s: SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64()),
                keys: self.keys.clone(),
                result: self.run.result(&self.env),
            });
            self.save_pending();
            self.pending_error()?;
        }
        Ok(self.state())
    }

    /// Writes a person's finished episode if it is not on disk yet.
    fn save_pending(&mut self) {
        let Some(episode) = &self.unsaved else {
            return;
        };
        match self.setup.human.append(episode) {
            Ok((report, path)) => {
                tracing::info!(
                    "rater {}: episode {} {} in {} steps, SPL {:.3}; {} episodes, SPL {:.3}, in {}",
                    episode.rater,
                    episode.result.spec.index,
                    if episode.result.success {
                        "succeeded"
                    } else {
                        "failed"
                    },
                    episode.result.steps,
                    spl(
                        episode.result.success,
                        episode.result.shortest_path,
                        episode.result.path_length
                    ),
                    report.episodes,
                    report.spl,
                    path.display()
                );
                self.saved = Some(path.display().to_string());
                self.unsaved = None;
            }
            Err(e) => tracing::error!(
                "rater {}: episode {} could not be saved (tried again at the next request): {e}",
                episode.rater,
                episode.result.spec.index
            ),
        }
    }

    fn pending_error(&self) -> Result<(), ApiError> {
        match &self.unsaved {
            None => Ok(()),
            Some(e) => Err(ApiError::Internal(format!(
                "episode {} ended but could not be saved to {}; the viewer tries again at the \
                 next request (see its log)",
                e.result.spec.index,
                self.setup.human.results_file(&e.rater).display()
            ))),
        }
    }

    fn state(&self) -> EpisodeState {
        let running = self.env.running();
        let start = self.run.start_info();
        let result = (!running).then(|| self.run.result(&self.env));
        let outcome = match &result {
            None => Outcome::Running,
            Some(r) if r.success => Outcome::Success,
            Some(_) => Outcome::Failure,
        };
        let mode = self.setup.mode();
        let step = self.run.steps();
        let distance = self.run.last().map_or(start.start_distance, |i| i.distance);
        EpisodeState {
            session: self.setup.id,
            mode,
            policy: self.setup.policy.name().to_string(),
            rater: match &self.setup.policy {
                SessionPolicy::Human { rater } => Some(rater.clone()),
                _ => None,
            },
            episode: self.setup.spec.index,
            home: self.setup.spec.home,
            floor: self.setup.spec.floor,
            goal: GOAL_CLASSES.get(start.goal_class as usize).map_or_else(
                || format!("class {}", start.goal_class),
                |s| (*s).to_string(),
            ),
            step,
            step_limit: self.setup.config.sim.eval_steps,
            reward: self.run.last().map_or(0.0, |i| i.reward),
            episode_return: self.run.episode_return(),
            distance: (mode == SessionMode::Watch || !running).then_some(distance),
            collisions: self.run.collisions(),
            outcome,
            spl: result
                .as_ref()
                .map(|r| f64::from(spl(r.success, r.shortest_path, r.path_length))),
            soft_spl: result
                .as_ref()
                .map(|r| f64::from(soft_spl(r.start_distance, r.final_distance, r.path_length))),
            saved: self.saved.clone(),
            frame: format!("/api/sessions/{}/frame.png?step={step}", self.setup.id),
        }
    }

    fn frame(&mut self) -> Result<Arc<Vec<u8>>, ApiError> {
        let step = self.run.steps();
        if let Some((s, png)) = &self.png
            && *s == step
        {
            return Ok(Arc::clone(png));
        }
        let images = self
            .camera
            .render(&self.env)
            .map_err(|e| ApiError::internal("rendering the view", &e))?;
        let encoded = match self.setup.mode() {
            SessionMode::Play => match images {
                Some(v) => encode_png(v.width, v.height, v.rgb),
                None => {
                    let (w, h) = self.camera.size();
                    encode_png(w, h, &vec![90; w * h * 3])
                }
            },
            SessionMode::Watch => {
                let outcome = match (self.env.running(), self.run.success()) {
                    (true, _) => "",
                    (false, true) => "success",
                    (false, false) => "failure",
                };
                let Some(frames) = &self.frames else {
                    return Err(ApiError::Internal(
                        "the episode has no floor to draw".into(),
                    ));
                };
                let canvas = frames.draw(images, self.env.observation(), &self.run, outcome);
                encode_png(canvas.width(), canvas.height(), canvas.rgb())
            }
        }
        .map_err(|e| ApiError::internal("encoding the frame", &e))?;
        let png = Arc::new(encoded);
        self.png = Some((step, Arc::clone(&png)));
        Ok(png)
    }
}

fn outcome_name(outcome: Outcome) -> &'static str {
    match outcome {
        Outcome::Running => "running",
        Outcome::Success => "success",
        Outcome::Failure => "failure",
    }
}
