//! The extension module `sacnav._sacnav` of the Python package `sacnav`: a thin face over
//! the Rust types, never a second implementation. [`NavCore`] steps `sacnav-sim`'s
//! environments as a Rust collector does, its observations in buffers NumPy views without a
//! copy; [`FramePublisher`] puts their steps into a live replay; [`Replay`] samples the
//! store's crops with `sacnav-store`'s sampler into [`Crops`]; [`WeightsPublisher`] and
//! [`WeightsSubscriber`] carry any bytes over the run's weights service.
//!
//! Built by maturin (`pip install ./python`); the Python side (`python/sacnav/`) adds the
//! Gymnasium classes. In Python:
//!
//! ```python
//! import numpy as np, sacnav
//! env = sacnav.NavVectorEnv(config="easy", num_envs=2)
//! obs, info = env.reset(seed=0)
//! obs, reward, terminated, truncated, info = env.step(np.zeros((2, 2), np.float32))
//! ```

mod array_view;
mod config_arg;
mod crop_arrays;
mod nav_core;
mod nav_lane;
mod py_errors;
mod py_frame_publisher;
mod py_replay;
mod py_weights;

use pyo3::prelude::*;

pub use crop_arrays::Crops;
pub use nav_core::NavCore;
pub use py_frame_publisher::FramePublisher;
pub use py_replay::Replay;
pub use py_weights::{WeightsPublisher, WeightsSubscriber};

/// The TOML text of a preset built into the package ("default", "easy", "paper").
#[pyfunction]
fn preset_toml(name: &str) -> PyResult<String> {
    config_arg::PRESETS
        .iter()
        .find(|(p, _)| *p == name)
        .map(|(_, text)| text.to_string())
        .ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "no preset {name:?}; the presets are default, easy, paper"
            ))
        })
}

#[pymodule]
fn _sacnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<NavCore>()?;
    m.add_class::<FramePublisher>()?;
    m.add_class::<Replay>()?;
    m.add_class::<Crops>()?;
    m.add_class::<WeightsPublisher>()?;
    m.add_class::<WeightsSubscriber>()?;
    m.add_function(wrap_pyfunction!(preset_toml, m)?)?;
    m.add("SacnavError", py.get_type::<py_errors::SacnavError>())?;
    m.add("ConfigError", py.get_type::<py_errors::ConfigError>())?;
    m.add(
        "StoreNotFoundError",
        py.get_type::<py_errors::StoreNotFoundError>(),
    )?;
    m.add(
        "LayoutMismatchError",
        py.get_type::<py_errors::LayoutMismatchError>(),
    )?;
    m.add(
        "CollectorIdInUseError",
        py.get_type::<py_errors::CollectorIdInUseError>(),
    )?;
    m.add("ClosedError", py.get_type::<py_errors::ClosedError>())?;
    m.add(
        "ReplayTimeoutError",
        py.get_type::<py_errors::ReplayTimeoutError>(),
    )?;
    for (name, bit) in [
        (
            "FLAG_EPISODE_START",
            sacnav_shared::FrameFlags::EPISODE_START,
        ),
        ("FLAG_TERMINAL", sacnav_shared::FrameFlags::TERMINAL),
        ("FLAG_TRUNCATED", sacnav_shared::FrameFlags::TRUNCATED),
        ("FLAG_COLLISION", sacnav_shared::FrameFlags::COLLISION),
        ("FLAG_SUCCESS", sacnav_shared::FrameFlags::SUCCESS),
        ("FLAG_BUMPED", sacnav_shared::FrameFlags::BUMPED),
    ] {
        m.add(name, bit)?;
    }
    m.add(
        "GOAL_CLASSES",
        sacnav_shared::GOAL_CLASSES
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>(),
    )?;
    m.add("LIDAR_RAYS", sacnav_shared::LIDAR_RAYS)?;
    Ok(())
}
