//! Running an episode set with a policy, in parallel across cores, deterministically.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use sacnav_shared::{Config, Modality};

use crate::episode_progress::EpisodeProgress;
use crate::episode_run::EpisodeRun;
use crate::eval_policy::{
    EvalPolicy, LearnedPolicy, OraclePolicy, TgtPolicy, policy_seed, random_baseline,
    roomba_baseline,
};
use crate::metrics::EpisodeResult;
use sacnav_sim::EpisodeSpec;
use sacnav_sim::{Env, EpisodeMode, ResetError};

/// The policies `eval` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EvalPolicyName {
    /// Uniform random twists.
    Random,
    /// The Roomba baseline.
    Roomba,
    /// Topological graph traversal.
    Tgt,
    /// The geodesic oracle.
    Oracle,
    /// A learner checkpoint's actor (its weights given to [`run_eval_learned`]).
    Learned,
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// An episode could not start.
    #[error(transparent)]
    Reset(#[from] ResetError),
    /// The learned policy could not be built.
    #[error(transparent)]
    Policy(#[from] sacnav_policy::FramePolicyError),
    /// The learned policy's camera could not start.
    #[error(transparent)]
    Camera(#[from] sacnav_sim::render::RenderError),
    /// `Learned` without weights, or weights for a scripted policy.
    #[error("the learned policy needs weights, and only it takes them")]
    Weights,
}

impl EvalPolicyName {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            EvalPolicyName::Random => "random",
            EvalPolicyName::Roomba => "roomba",
            EvalPolicyName::Tgt => "tgt",
            EvalPolicyName::Oracle => "oracle",
            EvalPolicyName::Learned => "learned",
        }
    }

    /// The policy as it acts in episode `spec` of an evaluation: seeded from the episode as
    /// [`run_eval`] seeds it, so it takes the same actions there; `weights` as for
    /// [`run_episode`].
    pub fn agent(
        self,
        spec: &EpisodeSpec,
        config: &Config,
        weights: Option<(&[u8], &[Modality])>,
    ) -> Result<Box<dyn EvalPolicy>, EvalError> {
        self.make(policy_seed(spec.seed), config, weights)
    }

    pub(crate) fn make(
        self,
        seed: u64,
        config: &Config,
        weights: Option<(&[u8], &[Modality])>,
    ) -> Result<Box<dyn EvalPolicy>, EvalError> {
        let sim = &config.sim;
        Ok(match (self, weights) {
            (EvalPolicyName::Random, None) => Box::new(random_baseline(seed, sim)),
            (EvalPolicyName::Roomba, None) => Box::new(roomba_baseline(seed, sim)),
            (EvalPolicyName::Tgt, None) => Box::new(TgtPolicy::new(sim)),
            (EvalPolicyName::Oracle, None) => Box::new(OraclePolicy::new(sim)),
            (EvalPolicyName::Learned, Some((w, blank))) => {
                Box::new(LearnedPolicy::new(w, config, seed)?.blanking(&config.layout, blank))
            }
            _ => return Err(EvalError::Weights),
        })
    }
}

/// Runs one episode; `weights` are the learned policy's, with the modalities it must read
/// blanked ([`run_eval_learned_blanking`]).
pub fn run_episode(
    env: &mut Env,
    spec: &EpisodeSpec,
    policy: EvalPolicyName,
    config: &Config,
    weights: Option<(&[u8], &[Modality])>,
) -> Result<EpisodeResult, EvalError> {
    let mut run = EpisodeRun::start(env, spec)?;
    let mut agent = policy.agent(spec, config, weights)?;
    agent.begin(env);
    while env.running() {
        let action = agent.act(env);
        if run.step(env, action).is_none() {
            break;
        }
    }
    Ok(run.result(env))
}

/// `threads` when given, else one per core.
pub fn threads_or_every_core(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Runs every episode of `specs` with the scripted `policy` on `threads` threads (each with
/// its own environment); results come back in episode order, identical whatever the thread
/// count. On a terminal a progress bar ([`EpisodeProgress`]) shows the episodes done.
pub fn run_eval(
    config: &Config,
    policy: EvalPolicyName,
    specs: &[EpisodeSpec],
    threads: usize,
) -> Result<Vec<EpisodeResult>, EvalError> {
    run_policy(config, policy, None, specs, threads)
}

/// Runs every episode of `specs` with the learned policy of weights `record` (as
/// [`sacnav_policy::policy_bytes_from_checkpoint`] gives them), the camera on in every
/// environment; like [`run_eval`] otherwise.
pub fn run_eval_learned(
    config: &Config,
    record: &[u8],
    specs: &[EpisodeSpec],
    threads: usize,
) -> Result<Vec<EpisodeResult>, EvalError> {
    run_eval_learned_blanking(config, record, &[], specs, threads)
}

/// [`run_eval_learned`] with `blank` zeroed in every frame the network reads
/// ([`LearnedPolicy::blanking`]): an ablation of what the policy relies on.
pub fn run_eval_learned_blanking(
    config: &Config,
    record: &[u8],
    blank: &[Modality],
    specs: &[EpisodeSpec],
    threads: usize,
) -> Result<Vec<EpisodeResult>, EvalError> {
    run_policy(
        config,
        EvalPolicyName::Learned,
        Some((record, blank)),
        specs,
        threads,
    )
}

fn run_policy(
    config: &Config,
    policy: EvalPolicyName,
    weights: Option<(&[u8], &[Modality])>,
    specs: &[EpisodeSpec],
    threads: usize,
) -> Result<Vec<EpisodeResult>, EvalError> {
    run_parallel(
        config,
        weights.is_some(),
        specs,
        threads,
        policy.name(),
        || Ok(()),
        |_, env, spec| run_episode(env, spec, policy, config, weights),
    )
}

/// Runs `episode` on every episode of `specs` on `threads` threads, each with its own
/// environment (its camera on when `camera`) and its own state from `init`; the results come
/// back in episode order, and the first error stops the rest. On a terminal a progress bar
/// named `label` shows the episodes done.
pub(crate) fn run_parallel<S, R, E>(
    config: &Config,
    camera: bool,
    specs: &[EpisodeSpec],
    threads: usize,
    label: &str,
    init: impl Fn() -> Result<S, E> + Sync,
    episode: impl Fn(&mut S, &mut Env, &EpisodeSpec) -> Result<R, E> + Sync,
) -> Result<Vec<R>, E>
where
    R: Send,
    E: Send + From<sacnav_sim::render::RenderError>,
{
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(specs.len()));
    let failure = Mutex::new(None);
    let progress = EpisodeProgress::new(label, specs.len());
    let fail = |e: E| *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(specs.len().max(1)) {
            scope.spawn(|| {
                let mut env = Env::new(config, EpisodeMode::Eval);
                if camera && let Err(e) = env.enable_camera() {
                    return fail(e.into());
                }
                let mut state = match init() {
                    Ok(s) => s,
                    Err(e) => return fail(e),
                };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(spec) = specs.get(i) else { break };
                    match episode(&mut state, &mut env, spec) {
                        Ok(r) => {
                            results
                                .lock()
                                .unwrap_or_else(|p| p.into_inner())
                                .push((i, r));
                            progress.episode_done();
                        }
                        Err(e) => {
                            // Stops the other threads at their next episode.
                            next.store(specs.len(), Ordering::Relaxed);
                            return fail(e);
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|(i, _)| *i);
    Ok(results.into_iter().map(|(_, r)| r).collect())
}
