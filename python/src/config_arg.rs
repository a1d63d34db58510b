//! The config a Python caller names: a preset embedded in the package, or a TOML file.

use std::path::Path;

use pyo3::PyResult;
use sacnav_shared::{CollisionMode, Config};

use crate::py_errors::config_err;

/// The presets built into the package: the default, `configs/easy.toml` and
/// `configs/paper.toml` as the repository holds them.
pub(crate) const PRESETS: [(&str, &str); 3] = [
    ("default", ""),
    ("easy", include_str!("../../configs/easy.toml")),
    ("paper", include_str!("../../configs/paper.toml")),
];

/// The checked config of `name` (a preset's name, or a TOML file's path; `None`: the
/// defaults), its collision mode replaced by `collisions` when given.
pub(crate) fn load_config(name: Option<&str>, collisions: Option<&str>) -> PyResult<Config> {
    let mut config = match name {
        None => Config::load(None).map_err(|e| config_err(&e))?,
        Some(n) => match PRESETS.iter().find(|(p, _)| *p == n) {
            Some((preset, text)) => {
                Config::from_toml(text, &format!("preset {preset}")).map_err(|e| config_err(&e))?
            }
            None => Config::load(Some(Path::new(n))).map_err(|e| config_err(&e))?,
        },
    };
    if let Some(mode) = collisions {
        config.sim.collision = match mode {
            "stuck" => CollisionMode::Stuck,
            "slide" => CollisionMode::Slide,
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "collisions must be \"stuck\" or \"slide\", got {other:?}"
                )));
            }
        };
    }
    Ok(config)
}
