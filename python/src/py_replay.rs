//! `Replay`: a run's replay store mapped read-only, its crops sampled into `Crops`.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacnav_shared::{FrameLayout, MAX_UNROLL_LIMIT, MIN_CROP_LEN};
use sacnav_store::{CropSampler, SampleError, committed_unrolls};

use crate::config_arg::load_config;
use crate::crop_arrays::Crops;
use crate::py_errors::{LayoutMismatchError, sacnav_err, store_open_err};

/// The store of a run (a replay writing it, or one that has stopped), mapped read-only; crops
/// are copied once from the shards into a `Crops`' buffers, under each record's seqlock (a
/// crop whose unroll is evicted while it is copied is drawn again).
#[pyclass(module = "sacnav._sacnav")]
#[derive(Debug)]
pub struct Replay {
    run_dir: PathBuf,
    sampler: CropSampler,
    layout: FrameLayout,
}

fn sample_err(e: &SampleError) -> PyErr {
    match e {
        SampleError::Layout { .. } => LayoutMismatchError::new_err(e.to_string()),
        _ => sacnav_err(e),
    }
}

#[pymethods]
impl Replay {
    /// Maps the store of `run_dir`. With `config` (a preset or a TOML file), a store of
    /// another frame layout is refused with `LayoutMismatchError` naming both; a run directory
    /// without a store raises `StoreNotFoundError`. `seed` seeds the crop draws.
    #[new]
    #[pyo3(signature = (run_dir, config=None, seed=0))]
    fn new(run_dir: PathBuf, config: Option<&str>, seed: u64) -> PyResult<Self> {
        let expected = match config {
            Some(c) => Some(load_config(Some(c), None)?.layout),
            None => None,
        };
        let sampler =
            CropSampler::open(&run_dir, expected.as_ref(), seed).map_err(|e| store_open_err(&e))?;
        let layout = sampler.layout().clone();
        Ok(Self {
            run_dir,
            sampler,
            layout,
        })
    }

    /// The store's frame layout.
    #[getter]
    fn layout(&self) -> String {
        self.layout.to_string()
    }

    /// The store's frame layout hash.
    #[getter]
    fn layout_hash(&self) -> u64 {
        self.layout.hash()
    }

    /// Samples `batch` crops of `crop_len` steps, uniformly over every crop position of the
    /// committed unrolls (the Rust learner's sampler), into `out` (a `Crops` of that shape
    /// from an earlier call, filled again in place) or a new `Crops`; returns it. The GIL is
    /// released while crops are copied.
    #[pyo3(signature = (batch, crop_len, out=None))]
    fn sample(
        &mut self,
        py: Python<'_>,
        batch: usize,
        crop_len: usize,
        out: Option<Py<Crops>>,
    ) -> PyResult<Py<Crops>> {
        if batch == 0 {
            return Err(PyValueError::new_err("batch must be at least 1"));
        }
        if crop_len < MIN_CROP_LEN as usize || crop_len > MAX_UNROLL_LIMIT as usize {
            return Err(PyValueError::new_err(format!(
                "crop_len must be within {MIN_CROP_LEN}..={MAX_UNROLL_LIMIT}, got {crop_len}"
            )));
        }
        let out = match out {
            Some(o) => {
                let c = o.borrow(py);
                if c.batch.batch() != batch || c.batch.crop_len() != crop_len {
                    return Err(PyValueError::new_err(format!(
                        "out holds {} crops of {} steps, asked for {batch} of {crop_len}",
                        c.batch.batch(),
                        c.batch.crop_len()
                    )));
                }
                if c.layout.hash() != self.layout.hash() {
                    return Err(LayoutMismatchError::new_err(format!(
                        "out was made for frame layout {}, the store has {}",
                        c.layout, self.layout
                    )));
                }
                drop(c);
                o
            }
            None => Py::new(py, Crops::new(&self.layout, batch, crop_len))?,
        };
        {
            let mut crops = out.borrow_mut(py);
            let target = &mut crops.batch;
            let sampler = &mut self.sampler;
            py.detach(|| sampler.sample(target))
                .map_err(|e| sample_err(&e))?;
        }
        Ok(out)
    }

    /// The store's counters: `inserted_frames` and `inserted_unrolls` (committed over its
    /// life), `live_frames`, `live_unrolls`, `evicted_unrolls`, and this reader's
    /// `sampled_crops`, `torn` (crops redrawn because their unroll was evicted mid-copy),
    /// `misses`.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.sampler.counters();
        let s = self.sampler.stats();
        let d = PyDict::new(py);
        d.set_item("inserted_frames", c.committed_frames)?;
        d.set_item("inserted_unrolls", c.committed_unrolls)?;
        d.set_item("live_frames", c.live_frames)?;
        d.set_item("live_unrolls", c.live_unrolls)?;
        d.set_item("evicted_unrolls", c.evicted_unrolls)?;
        d.set_item("sampled_crops", s.crops)?;
        d.set_item("torn", s.torn)?;
        d.set_item("misses", s.misses)?;
        Ok(d)
    }

    /// Every committed unroll now live, in commit order: dicts of `seq`, `collector_id`,
    /// `episode_id`, `first_step`, `len`, `flags` and `bad_frames` (frames failing the store's
    /// checks: magic, layout, sequence, finite floats, checksum).
    fn unrolls<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let list = committed_unrolls(&self.run_dir).map_err(|e| store_open_err(&e))?;
        list.iter()
            .map(|u| {
                let d = PyDict::new(py);
                d.set_item("seq", u.seq)?;
                d.set_item("collector_id", u.collector_id)?;
                d.set_item("episode_id", u.episode_id)?;
                d.set_item("first_step", u.first_step)?;
                d.set_item("len", u.len)?;
                d.set_item("flags", u.flags)?;
                d.set_item("bad_frames", u.bad_frames)?;
                Ok(d)
            })
            .collect()
    }

    /// Unroll `seq` as one crop of `MAX_UNROLL` steps (its own first, then padding, as
    /// `valid` shows), or `None` when it is not live.
    fn read_unroll(&self, py: Python<'_>, seq: u64) -> PyResult<Option<Py<Crops>>> {
        let mut crops = Crops::new(&self.layout, 1, MAX_UNROLL_LIMIT as usize);
        match self
            .sampler
            .read_unroll(seq, &mut crops.batch)
            .map_err(|e| sample_err(&e))?
        {
            Some(info) => {
                crops.batch.crops[0] = info;
                Ok(Some(Py::new(py, crops)?))
            }
            None => Ok(None),
        }
    }
}
