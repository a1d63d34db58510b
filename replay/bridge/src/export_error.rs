//! Why an export stops.

use sacnav_shared::{FanInError, RunIpcError};

use crate::bridge_keys::NameError;
use crate::bridge_session::SessionError;
use crate::registration::RegisterError;

/// Why the export stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A run or export name cannot be used.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The zenoh session could not be opened.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The import refused this export.
    #[error("the import refused this export: {0}")]
    Refused(#[source] RegisterError),
    /// A zenoh declaration failed.
    #[error("zenoh: {what}: {reason}")]
    Zenoh {
        /// What was declared.
        what: String,
        /// zenoh's message.
        reason: String,
    },
    /// iceoryx2 setup failed.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The local run's iceoryx2 side could not be joined.
    #[error(transparent)]
    FanIn(#[from] FanInError),
    /// Stopped before the import admitted the export.
    #[error("stopped before the import answered")]
    Stopped,
}

pub(crate) fn zenoh_error(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> ExportError {
    let what = what.into();
    move |e| ExportError::Zenoh {
        what,
        reason: e.to_string(),
    }
}
