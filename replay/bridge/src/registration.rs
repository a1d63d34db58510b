//! An export's request to carry a range of collector ids, and the import's answer.

use serde::{Deserialize, Serialize};

use crate::id_range::IdRange;

/// What an export asks the import to admit (sent as JSON in the `register` query).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Registration {
    /// The export's name (its host, by default).
    pub name: String,
    /// The collector ids it carries.
    pub ids: IdRange,
    /// [`sacnav_shared::FrameLayout::hash`] of its run's config.
    pub layout_hash: u64,
}

/// Why the import refused an export.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
pub enum RegisterError {
    /// Another export carries some of the ids.
    #[error(
        "collector ids {ids} overlap ids {other_ids} of the export {other:?}: give each export its own --ids range"
    )]
    Overlap {
        /// The ids asked for.
        ids: IdRange,
        /// The export that has some of them.
        other: String,
        /// Its ids.
        other_ids: IdRange,
    },
    /// The same export name is still connected with these ids (a restart the import has
    /// not seen the end of yet): worth asking again shortly.
    #[error("an export named {name:?} with ids {ids} is still connected")]
    StillConnected {
        /// The name.
        name: String,
        /// Its ids.
        ids: IdRange,
    },
    /// A collector of the replay's own host publishes with one of the ids.
    #[error("collector id {id} of {ids} is already used by a collector on the replay's host")]
    LocalCollector {
        /// The id in use.
        id: u32,
        /// The ids asked for.
        ids: IdRange,
    },
    /// With these ids the replay would have more collectors than it takes.
    #[error(
        "with ids {ids} the replay would take {total} collectors (the other exports' and its own host's too), past its replay.max_collectors = {max}"
    )]
    TooMany {
        /// The ids asked for.
        ids: IdRange,
        /// Collectors the replay would then have.
        total: u64,
        /// The replay's `replay.max_collectors`.
        max: u32,
    },
    /// The export's frames have another layout than the replay's.
    #[error(
        "the export's frame layout (hash {theirs:016x}) differs from the replay's ({ours:016x}): both sides need the same [layout] config"
    )]
    Layout {
        /// The export's layout hash.
        theirs: u64,
        /// The import's.
        ours: u64,
    },
    /// The request was not a registration.
    #[error("not a registration: {0}")]
    Malformed(String),
}

impl RegisterError {
    /// Whether asking again later may succeed.
    pub fn is_transient(&self) -> bool {
        matches!(self, RegisterError::StillConnected { .. })
    }
}

/// The import's answer, sent back as JSON.
pub type RegisterAnswer = Result<(), RegisterError>;
