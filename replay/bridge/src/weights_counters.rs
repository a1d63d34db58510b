//! What the export's weights thread has done, read by its status.

use std::sync::atomic::AtomicU64;

/// Counters of the weights passed from the import to the local collectors.
#[derive(Debug, Default)]
pub(crate) struct WeightsCounters {
    pub(crate) forwarded: AtomicU64,
    pub(crate) refused: AtomicU64,
    /// Newest version passed on, plus one (0: none yet).
    pub(crate) version: AtomicU64,
}
