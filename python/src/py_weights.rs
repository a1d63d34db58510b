//! `WeightsPublisher` and `WeightsSubscriber`: any bytes (a PyTorch `state_dict` saved to
//! bytes, say) from a learner to collectors through the run's weights service, versioned and
//! checksummed as the Rust learner's weights are.

use std::path::PathBuf;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes};
use sacnav_shared::RunIpc;

use crate::py_errors::{ClosedError, sacnav_err};

/// The network hash a blob carries: XXH3-64 of `network`'s name. Collectors take only blobs
/// of their own network, so a Rust learner's blobs and a Python learner's never mix up.
fn network_hash(network: &str) -> u64 {
    xxhash_rust::xxh3::xxh3_64(format!("python:{network}").as_bytes())
}

fn run_ipc(run_dir: &PathBuf) -> PyResult<RunIpc> {
    RunIpc::for_dir(run_dir).map_err(|e| sacnav_err(&e))
}

/// A learner's side: `publish(data, version)` writes the bytes once, in place, into a loaned
/// sample; the service keeps the newest for collectors that attach later.
#[pyclass(module = "sacnav._sacnav", unsendable)]
#[derive(Debug)]
pub struct WeightsPublisher {
    inner: Option<sacnav_shared::WeightsPublisher>,
}

#[pymethods]
impl WeightsPublisher {
    /// Joins the weights service of the run in `run_dir` (which must exist) for blobs of
    /// network `network`.
    #[new]
    #[pyo3(signature = (run_dir, network="torch"))]
    fn new(run_dir: PathBuf, network: &str) -> PyResult<Self> {
        let run = run_ipc(&run_dir)?;
        let inner = sacnav_shared::WeightsPublisher::connect(&run, network_hash(network))
            .map_err(|e| sacnav_err(&e))?;
        Ok(Self { inner: Some(inner) })
    }

    /// Publishes `data` (bytes or bytearray) as `version`; returns how many subscribers got
    /// it now (later ones get the newest when they attach).
    fn publish(&mut self, data: &Bound<'_, PyAny>, version: u64) -> PyResult<usize> {
        let inner = self
            .inner
            .as_mut()
            .ok_or_else(|| ClosedError::new_err("this WeightsPublisher was closed"))?;
        let sent = if let Ok(b) = data.cast::<PyBytes>() {
            inner.publish(version, b.as_bytes())
        } else if let Ok(b) = data.cast::<PyByteArray>() {
            inner.publish(version, &b.to_vec())
        } else {
            return Err(PyTypeError::new_err(format!(
                "data must be bytes or bytearray, got {}",
                data.get_type().name()?
            )));
        };
        sent.map_err(|e| sacnav_err(&e))
    }

    /// Hands the newest blob to subscribers that attached since; call it now and then while
    /// nothing new is published.
    fn serve_late_subscribers(&self) {
        if let Some(p) = &self.inner {
            p.serve_late_subscribers();
        }
    }

    /// Leaves the service.
    fn close(&mut self) {
        self.inner = None;
    }
}

/// A collector's side: `newest()` gives the newest intact blob of its network received since
/// the last call; blobs failing their checks (length, checksum, network) are counted in
/// `refused` and skipped.
#[pyclass(module = "sacnav._sacnav", unsendable)]
#[derive(Debug)]
pub struct WeightsSubscriber {
    inner: Option<sacnav_shared::WeightsSubscriber>,
}

#[pymethods]
impl WeightsSubscriber {
    /// Joins the weights service of the run in `run_dir` (which must exist), for blobs of
    /// network `network`.
    #[new]
    #[pyo3(signature = (run_dir, network="torch"))]
    fn new(run_dir: PathBuf, network: &str) -> PyResult<Self> {
        let run = run_ipc(&run_dir)?;
        let name = format!("py-weights-{}", std::process::id());
        let inner = sacnav_shared::WeightsSubscriber::connect(&run, &name, network_hash(network))
            .map_err(|e| sacnav_err(&e))?;
        Ok(Self { inner: Some(inner) })
    }

    /// `(version, bytes)` of the newest intact blob since the last call, or `None`.
    fn newest<'py>(&mut self, py: Python<'py>) -> PyResult<Option<(u64, Bound<'py, PyBytes>)>> {
        let inner = self
            .inner
            .as_mut()
            .ok_or_else(|| ClosedError::new_err("this WeightsSubscriber was closed"))?;
        Ok(inner
            .newest()
            .map(|(version, bytes)| (version, PyBytes::new(py, &bytes))))
    }

    /// Blobs refused so far.
    #[getter]
    fn refused(&self) -> u64 {
        self.inner.as_ref().map_or(0, |s| s.refused())
    }

    /// Leaves the service.
    fn close(&mut self) {
        self.inner = None;
    }
}
