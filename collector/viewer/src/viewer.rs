//! The viewer's state: the run, its episode sets and the open sessions.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use sacnav_eval::{EpisodeSpec, EvalPolicyName, EvalReport, episode_set};
use sacnav_shared::{CheckpointDir, Config, RunDir};
use sacnav_sim::home::Split;
use serde::Serialize;
use tokio::sync::oneshot;

use crate::api_error::ApiError;
use crate::episode_state::EpisodeState;
use crate::human_log::{HumanEpisode, HumanLog};
use crate::key::Key;
use crate::key_rate::KeyRate;
use crate::session::{Command, SessionPolicy, SessionSetup, SpawnedSession, spawn_session};
use crate::viewer_options::ViewerOptions;

/// The baselines a person can watch, strongest first.
const BASELINES: [EvalPolicyName; 4] = [
    EvalPolicyName::Oracle,
    EvalPolicyName::Tgt,
    EvalPolicyName::Roomba,
    EvalPolicyName::Random,
];

/// Longest rater name, characters.
pub const RATER_NAME_MAX: usize = 32;

/// Why the viewer could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// The options give no episode.
    #[error("the {split} episode set is empty (--episodes-per-floor {per_floor})")]
    EmptySet {
        /// The split.
        split: &'static str,
        /// Episodes per floor asked for.
        per_floor: usize,
    },
    /// The raters' set is empty.
    #[error("the raters' set is empty (--per-home {0})")]
    NoRaterEpisodes(usize),
}

/// What the page needs to know of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// The run directory.
    pub dir: String,
    /// The split the episodes come from.
    pub split: String,
    /// The collision mode.
    pub mode: String,
    /// The step limit of an episode.
    pub step_limit: u32,
    /// Episodes in the split's set (indices `0..episodes`).
    pub episodes: usize,
    /// The raters' episodes (indices into the set), one per home by default.
    pub rater_episodes: Vec<RaterEpisode>,
    /// The policies a person can watch: baselines, then the run's checkpoints.
    pub policies: Vec<String>,
    /// Steps a second a session takes at most.
    pub steps_per_second: f64,
}

/// One episode of the raters' set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RaterEpisode {
    /// Its index in the split's set.
    pub index: usize,
    /// Its home.
    pub home: u64,
    /// Its floor.
    pub floor: u32,
}

/// What one rater has done.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RaterInfo {
    /// The rater.
    pub rater: String,
    /// Their finished episodes, in the order they ended.
    pub finished: Vec<HumanEpisode>,
    /// Their report (absent before their first episode).
    pub report: Option<EvalReport>,
}

struct SessionHandle {
    commands: Sender<Command>,
    thread: JoinHandle<()>,
    rate: KeyRate,
    /// The rater and episode of a play session.
    play: Option<(String, usize)>,
}

/// A run opened for people: its episode sets, its policies and the sessions open on it.
/// Every request of the page is a method here; [`crate::router`] maps them onto HTTP.
pub struct Viewer {
    run: RunDir,
    config: Arc<Config>,
    options: ViewerOptions,
    specs: Vec<EpisodeSpec>,
    rater_set: Vec<usize>,
    human: Arc<HumanLog>,
    sessions: Mutex<HashMap<u64, SessionHandle>>,
    next_id: AtomicU64,
}

impl std::fmt::Debug for Viewer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Viewer")
            .field("run", &self.run)
            .field("options", &self.options)
            .field("episodes", &self.specs.len())
            .finish_non_exhaustive()
    }
}

impl Viewer {
    /// The viewer of `run` with `config` (the one its learner trained with, for its
    /// checkpoints); `config.sim.collision` is set to the options' mode.
    pub fn new(
        run: RunDir,
        mut config: Config,
        options: ViewerOptions,
    ) -> Result<Self, ViewerError> {
        config.sim.collision = options.mode;
        let split = Split::from(options.split);
        let specs = episode_set(split, options.episodes_per_floor, &config.home);
        if specs.is_empty() {
            return Err(ViewerError::EmptySet {
                split: split.name(),
                per_floor: options.episodes_per_floor,
            });
        }
        let mut per_home: HashMap<u64, usize> = HashMap::new();
        let rater_set: Vec<usize> = specs
            .iter()
            .filter(|s| {
                let n = per_home.entry(s.home).or_default();
                *n += 1;
                *n <= options.per_home
            })
            .map(|s| s.index)
            .collect();
        if rater_set.is_empty() {
            return Err(ViewerError::NoRaterEpisodes(options.per_home));
        }
        let human = Arc::new(HumanLog::new(
            run.clone(),
            split.name(),
            options.mode.name(),
        ));
        Ok(Self {
            run,
            config: Arc::new(config),
            options,
            specs,
            rater_set,
            human,
            sessions: Mutex::new(HashMap::new()),
            next_id: AtomicU64::new(1),
        })
    }

    /// The people's episodes of this run.
    pub fn human_log(&self) -> &HumanLog {
        &self.human
    }

    /// The episode set.
    pub fn episodes(&self) -> &[EpisodeSpec] {
        &self.specs
    }

    /// The config episodes run with.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// What the page shows of the run.
    pub fn info(&self) -> RunInfo {
        RunInfo {
            dir: self.run.root().display().to_string(),
            split: Split::from(self.options.split).name().to_string(),
            mode: self.options.mode.name().to_string(),
            step_limit: self.config.sim.eval_steps,
            episodes: self.specs.len(),
            rater_episodes: self
                .rater_set
                .iter()
                .map(|&i| RaterEpisode {
                    index: i,
                    home: self.specs[i].home,
                    floor: self.specs[i].floor,
                })
                .collect(),
            policies: self.policies().into_iter().map(|(n, _)| n).collect(),
            steps_per_second: self.options.steps_per_second,
        }
    }

    /// The policies to watch with what each is: the baselines, then every complete
    /// checkpoint of the run (the learner's, then the report's best), oldest first.
    fn policies(&self) -> Vec<(String, SessionPolicy)> {
        let mut all: Vec<(String, SessionPolicy)> = BASELINES
            .iter()
            .map(|&p| (p.name().to_string(), SessionPolicy::Scripted(p)))
            .collect();
        for folder in [self.run.checkpoints(), self.run.best_checkpoints()] {
            let Ok(entries) = std::fs::read_dir(&folder) else {
                continue;
            };
            let mut found: Vec<(u64, std::path::PathBuf)> = entries
                .filter_map(Result::ok)
                .filter_map(|e| {
                    let name = e.file_name().into_string().ok()?;
                    let updates = name.strip_prefix("ckpt-")?.parse::<u64>().ok()?;
                    Some((updates, e.path()))
                })
                .filter(|(_, p)| CheckpointDir::new(p).is_complete())
                .collect();
            found.sort();
            for (_, path) in found {
                let rel = path.strip_prefix(self.run.root()).unwrap_or(&path);
                let name = format!("checkpoint:{}", rel.display());
                all.push((name.clone(), SessionPolicy::Checkpoint { name, path }));
            }
        }
        all
    }

    /// What rater `rater` has done.
    pub fn rater(&self, rater: &str) -> Result<RaterInfo, ApiError> {
        check_rater(rater)?;
        let finished = self
            .human
            .finished(rater)
            .map_err(|e| ApiError::internal("reading the rater's episodes", &e))?;
        let report = (!finished.is_empty()).then(|| self.human.report(rater, &finished));
        Ok(RaterInfo {
            rater: rater.to_string(),
            finished,
            report,
        })
    }

    fn spec(&self, episode: usize) -> Result<EpisodeSpec, ApiError> {
        self.specs.get(episode).copied().ok_or_else(|| {
            ApiError::NotFound(format!(
                "no episode {episode} in the {} set: it has episodes 0 to {} ({} a floor)",
                Split::from(self.options.split).name(),
                self.specs.len() - 1,
                self.options.episodes_per_floor
            ))
        })
    }

    /// Starts watching `policy` (a name of [`RunInfo::policies`]) on `episode`.
    pub async fn watch(&self, policy: &str, episode: usize) -> Result<EpisodeState, ApiError> {
        let spec = self.spec(episode)?;
        let mut policies = self.policies();
        let Some(i) = policies.iter().position(|(n, _)| n == policy) else {
            let known: Vec<&str> = policies.iter().map(|(n, _)| n.as_str()).collect();
            return Err(ApiError::BadRequest(format!(
                "unknown policy {policy:?}; this run has: {}",
                known.join(", ")
            )));
        };
        let (_, chosen) = policies.swap_remove(i);
        self.open(chosen, spec, None).await
    }

    /// Starts rater `rater` driving `episode` (one of [`RunInfo::rater_episodes`]): refused
    /// while they drive it in another session, and once they have finished it.
    pub async fn play(&self, rater: &str, episode: usize) -> Result<EpisodeState, ApiError> {
        check_rater(rater)?;
        let spec = self.spec(episode)?;
        if !self.rater_set.contains(&episode) {
            let list: Vec<String> = self.rater_set.iter().map(|i| i.to_string()).collect();
            return Err(ApiError::NotFound(format!(
                "episode {episode} is not in the raters' set ({} a home): {}",
                self.options.per_home,
                list.join(", ")
            )));
        }
        let finished = self
            .human
            .finished(rater)
            .map_err(|e| ApiError::internal("reading the rater's episodes", &e))?;
        if let Some(done) = finished.iter().find(|e| e.result.spec.index == episode) {
            return Err(ApiError::Conflict(format!(
                "rater {rater} has finished episode {episode} already ({} in {} steps); a rater \
                 drives each episode once",
                if done.result.success {
                    "success"
                } else {
                    "failure"
                },
                done.result.steps
            )));
        }
        let policy = SessionPolicy::Human {
            rater: rater.to_string(),
        };
        self.open(policy, spec, Some((rater.to_string(), episode)))
            .await
    }

    async fn open(
        &self,
        policy: SessionPolicy,
        spec: EpisodeSpec,
        play: Option<(String, usize)>,
    ) -> Result<EpisodeState, ApiError> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let first = {
            let mut sessions = self.lock();
            sessions.retain(|_, h| !h.thread.is_finished());
            if let Some(key) = &play
                && let Some((other, _)) =
                    sessions.iter().find(|(_, h)| h.play.as_ref() == Some(key))
            {
                return Err(ApiError::Conflict(format!(
                    "rater {} is driving episode {} in another tab (session {other}); finish or \
                     close it there, or wait {} s for it to time out",
                    key.0,
                    key.1,
                    self.options.idle.as_secs()
                )));
            }
            if sessions.len() >= self.options.max_sessions {
                return Err(ApiError::TooManyRequests(format!(
                    "{} sessions are open, the most this viewer keeps; close a tab (or wait {} s \
                     for an idle one to time out)",
                    sessions.len(),
                    self.options.idle.as_secs()
                )));
            }
            let setup = SessionSetup {
                id,
                policy,
                spec,
                config: Arc::clone(&self.config),
                human: Arc::clone(&self.human),
                idle: self.options.idle,
            };
            let SpawnedSession {
                commands,
                thread,
                first,
            } = spawn_session(setup)
                .map_err(|e| ApiError::internal("starting a session thread", &e))?;
            sessions.insert(
                id,
                SessionHandle {
                    commands,
                    thread,
                    rate: KeyRate::new(
                        self.options.steps_per_second,
                        self.options.steps_per_second,
                    ),
                    play,
                },
            );
            first
        };
        match first.await {
            Ok(Ok(state)) => Ok(state),
            Ok(Err(e)) => {
                self.lock().remove(&id);
                Err(e)
            }
            Err(_) => {
                self.lock().remove(&id);
                Err(ApiError::Internal(format!(
                    "session {id} stopped as it started"
                )))
            }
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<u64, SessionHandle>> {
        self.sessions.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn gone(&self, id: u64) -> ApiError {
        ApiError::Gone(format!(
            "session {id} has ended (closed, or idle for more than {} s); start the episode again",
            self.options.idle.as_secs()
        ))
    }

    /// Sends `command` to session `id`, first taking a step's token when `step`.
    async fn ask<T>(
        &self,
        id: u64,
        step: bool,
        command: impl FnOnce(oneshot::Sender<Result<T, ApiError>>) -> Command,
    ) -> Result<T, ApiError> {
        let (reply, answer) = oneshot::channel();
        {
            let mut sessions = self.lock();
            let Some(handle) = sessions.get_mut(&id) else {
                return Err(if id > 0 && id < self.next_id.load(Ordering::Relaxed) {
                    self.gone(id)
                } else {
                    ApiError::NotFound(format!("no session {id}"))
                });
            };
            if step && !handle.rate.take(Instant::now()) {
                return Err(ApiError::TooManyRequests(format!(
                    "too many steps: a session takes at most {} a second; this one was not \
                     applied",
                    handle.rate.per_second()
                )));
            }
            if handle.commands.send(command(reply)).is_err() {
                sessions.remove(&id);
                return Err(self.gone(id));
            }
        }
        answer.await.map_err(|_| self.gone(id))?
    }

    /// One step of session `id`: its policy's (watch, `key` none) or `key`'s (play).
    pub async fn step(&self, id: u64, key: Option<Key>) -> Result<EpisodeState, ApiError> {
        self.ask(id, true, |reply| Command::Step { key, reply })
            .await
    }

    /// Where session `id` stands.
    pub async fn state(&self, id: u64) -> Result<EpisodeState, ApiError> {
        self.ask(id, false, |reply| Command::State { reply }).await
    }

    /// Session `id`'s current frame, PNG: every panel (watch) or the camera view (play).
    pub async fn frame(&self, id: u64) -> Result<Arc<Vec<u8>>, ApiError> {
        self.ask(id, false, |reply| Command::Frame { reply }).await
    }

    /// Closes session `id`; a person's unfinished episode is not scored and can be driven
    /// again.
    pub fn close(&self, id: u64) -> Result<(), ApiError> {
        match self.lock().remove(&id) {
            Some(_) => Ok(()),
            None => Err(ApiError::NotFound(format!("no open session {id}"))),
        }
    }

    /// Sessions open now.
    pub fn open_sessions(&self) -> usize {
        let mut sessions = self.lock();
        sessions.retain(|_, h| !h.thread.is_finished());
        sessions.len()
    }

    /// How long a session waits for its next request.
    pub fn idle(&self) -> Duration {
        self.options.idle
    }
}

/// Checks a rater's name: it names their files.
fn check_rater(rater: &str) -> Result<(), ApiError> {
    let ok = !rater.is_empty()
        && rater.chars().count() <= RATER_NAME_MAX
        && rater
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(ApiError::BadRequest(format!(
            "rater name {rater:?}: use 1 to {RATER_NAME_MAX} letters, digits, - or _"
        )))
    }
}
