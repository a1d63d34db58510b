//! The exceptions the package raises, and the conversion of the Rust errors into them.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyException;

create_exception!(
    sacnav,
    SacnavError,
    PyException,
    "Base class of every error sacnav raises for what it cannot do."
);
create_exception!(
    sacnav,
    ConfigError,
    SacnavError,
    "A config file that cannot be read, or a value out of its range (the message names the field)."
);
create_exception!(
    sacnav,
    StoreNotFoundError,
    SacnavError,
    "The run directory holds no replay store (no replay has run there)."
);
create_exception!(
    sacnav,
    LayoutMismatchError,
    SacnavError,
    "The store or the replay of a run uses another frame layout than the config (both are named)."
);
create_exception!(
    sacnav,
    CollectorIdInUseError,
    SacnavError,
    "Another live process publishes frames with this collector id."
);
create_exception!(
    sacnav,
    ClosedError,
    SacnavError,
    "The object was closed; make a new one."
);
create_exception!(
    sacnav,
    ReplayTimeoutError,
    SacnavError,
    "No replay took a frame within the publisher's timeout."
);

/// `e` and every error below it, joined by ": ".
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let more = s.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        source = s.source();
    }
    text
}

/// A [`SacnavError`] carrying `e` and its causes.
pub(crate) fn sacnav_err(e: &(dyn std::error::Error + 'static)) -> PyErr {
    SacnavError::new_err(chain(e))
}

/// The exception of a config that does not load.
pub(crate) fn config_err(e: &sacnav_shared::ConfigError) -> PyErr {
    ConfigError::new_err(chain(e))
}

/// The exception of a store that does not open: no store, another layout, or another failure.
pub(crate) fn store_open_err(e: &sacnav_store::StoreOpenError) -> PyErr {
    use sacnav_store::StoreOpenError as E;
    match e {
        E::Missing(_) => StoreNotFoundError::new_err(chain(e)),
        E::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            StoreNotFoundError::new_err(format!("{}: no such run directory", chain(e)))
        }
        E::Mismatch {
            field: "layout", ..
        } => LayoutMismatchError::new_err(chain(e)),
        _ => sacnav_err(e),
    }
}
