//! `FramePublisher`: a Python collector's frames into a live replay, through the same
//! iceoryx2 services and rules as a Rust collector's.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacnav_shared::{FrameHeader, FrameLayout, RunDir, RunIpc};
use sacnav_sim::Env;

use crate::config_arg::load_config;
use crate::py_errors::{
    ClosedError, CollectorIdInUseError, LayoutMismatchError, ReplayTimeoutError, sacnav_err,
};

/// How often a wait for the replay looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Publishes the steps of a `NavVectorEnv` of `num_envs` environments as collectors
/// `collector_id .. collector_id + num_envs` of the run in `run_dir`: each frame is written
/// into a loaned iceoryx2 sample (the observation body the env rendered, then its header and
/// checksum in place) and sent, never dropped; a frame no replay took is written and sent
/// again until one does or `timeout_s` passes.
#[pyclass(module = "sacnav._sacnav", unsendable)]
#[derive(Debug)]
pub struct FramePublisher {
    run_dir: PathBuf,
    layout: FrameLayout,
    first_id: u32,
    publishers: Vec<sacnav_shared::FramePublisher>,
    timeout: Duration,
    stop: AtomicBool,
}

impl FramePublisher {
    /// Refuses an env of another layout or other collector ids.
    pub(crate) fn check_fits(&self, layout: &FrameLayout, ids: &[u32]) -> PyResult<()> {
        if self.publishers.is_empty() {
            return Err(ClosedError::new_err("this FramePublisher was closed"));
        }
        if layout.hash() != self.layout.hash() {
            return Err(LayoutMismatchError::new_err(format!(
                "the env's frame layout is {layout}, the publisher's is {}",
                self.layout
            )));
        }
        let ours = (0..self.publishers.len() as u32).map(|k| self.first_id + k);
        if !ids.iter().copied().eq(ours) {
            return Err(PyValueError::new_err(format!(
                "the env's collector ids are {ids:?}, the publisher's {:?}: make both with the same collector_id and num_envs",
                self.collector_ids()
            )));
        }
        Ok(())
    }

    /// Publishes the frame of `env`'s last step as lane `k`: `body` is the observation the
    /// action was chosen on, as the env rendered it.
    pub(crate) fn publish(
        &mut self,
        py: Python<'_>,
        k: usize,
        env: &Env,
        collector_id: u32,
        episode_id: u64,
        body: &[u8],
    ) -> PyResult<()> {
        let started = Instant::now();
        let mut polled = Instant::now();
        let timeout = self.timeout;
        let publisher = &mut self.publishers[k];
        loop {
            if started.elapsed() > timeout {
                let run_dir = self.run_dir.display();
                return Err(ReplayTimeoutError::new_err(format!(
                    "no replay of {run_dir} took collector {collector_id}'s frame within {timeout:?}; is `sacnav launch` or `sacnav-replay run --dir {run_dir}` running?"
                )));
            }
            if polled.elapsed() >= SIGNAL_POLL {
                py.check_signals()?;
                polled = Instant::now();
            }
            if !publisher.has_replay() {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            let Some(mut sample) = publisher.loan(&self.stop).map_err(|e| sacnav_err(&e))? else {
                continue;
            };
            let payload = sample.payload_mut();
            payload.copy_from_slice(body);
            let mut header = FrameHeader::default();
            env.finish_frame(collector_id, episode_id, &mut header, payload);
            *sample.user_header_mut() = header;
            if publisher.send(sample).map_err(|e| sacnav_err(&e))? {
                return Ok(());
            }
        }
    }
}

#[pymethods]
impl FramePublisher {
    /// Joins the run in `run_dir` (created if missing) as collectors `collector_id ..
    /// collector_id + num_envs`, for frames of `config`'s layout. Raises
    /// `CollectorIdInUseError` when a live process publishes with one of those ids, and
    /// `LayoutMismatchError` when the run's replay uses another layout.
    #[new]
    #[pyo3(signature = (run_dir, collector_id=0, num_envs=1, config=None, timeout_s=30.0))]
    fn new(
        run_dir: PathBuf,
        collector_id: u32,
        num_envs: u32,
        config: Option<&str>,
        timeout_s: f64,
    ) -> PyResult<Self> {
        if !(timeout_s.is_finite() && timeout_s > 0.0) {
            return Err(PyValueError::new_err(format!(
                "timeout_s must be a positive number of seconds, got {timeout_s}"
            )));
        }
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let Some(last) = collector_id.checked_add(num_envs - 1) else {
            return Err(PyValueError::new_err(format!(
                "collector_id {collector_id} with num_envs {num_envs} overflows the collector ids"
            )));
        };
        let config = load_config(config, None)?;
        let dir = RunDir::new(&run_dir);
        dir.create().map_err(|e| sacnav_err(&e))?;
        if let Ok(text) = std::fs::read_to_string(dir.layout_file()) {
            let (theirs, ours) = (text.trim().to_string(), config.layout.to_string());
            if theirs != ours {
                return Err(LayoutMismatchError::new_err(format!(
                    "the replay in {} uses frame layout {theirs}, this config gives {ours}",
                    run_dir.display()
                )));
            }
        }
        let run = RunIpc::for_dir(&run_dir).map_err(|e| sacnav_err(&e))?;
        let mut publishers = Vec::with_capacity(num_envs as usize);
        for id in collector_id..=last {
            let p = sacnav_shared::FramePublisher::connect(&run, &config, id)
                .map_err(|e| sacnav_err(&e))?;
            if p.other_publishers() > 0 {
                return Err(CollectorIdInUseError::new_err(format!(
                    "collector id {id} of {} is in use by another live publisher; give this one another collector_id",
                    run_dir.display()
                )));
            }
            publishers.push(p);
        }
        Ok(Self {
            run_dir,
            layout: config.layout,
            first_id: collector_id,
            publishers,
            timeout: Duration::from_secs_f64(timeout_s),
            stop: AtomicBool::new(false),
        })
    }

    /// The collector ids it publishes as.
    #[getter]
    fn collector_ids(&self) -> Vec<u32> {
        (0..self.publishers.len() as u32)
            .map(|k| self.first_id + k)
            .collect()
    }

    /// Counters: `frames` delivered, `resends` (frames written again for a replay that
    /// attached after its predecessor died), `reconnects`.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let sum = |f: fn(&sacnav_shared::PublishStats) -> u64| {
            self.publishers.iter().map(|p| f(&p.stats())).sum::<u64>()
        };
        d.set_item("frames", sum(|s| s.frames))?;
        d.set_item("resends", sum(|s| s.resends))?;
        d.set_item("reconnects", sum(|s| s.reconnects))?;
        Ok(d)
    }

    /// Leaves the run's services.
    fn close(&mut self) {
        self.publishers.clear();
    }
}
