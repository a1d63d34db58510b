//! The store's counters alone, for processes that only keep pace with the store.

use std::path::{Path, PathBuf};

use memmap2::Mmap;

use crate::format::INDEX_FILE;
use crate::shard_dir::existing_shard_dir;
use crate::store_counters::StoreCounters;
use crate::store_files::{map_ro, read_index_header};
use crate::store_open_error::StoreOpenError;
use crate::store_read::index_counters;

/// A read-only map of a store's index alone (not its shards): its counters, as the writer
/// publishes them, for a collector that holds the run's sample-to-insert ratio.
pub struct StoreCounterView {
    path: PathBuf,
    index: Mmap,
}

impl std::fmt::Debug for StoreCounterView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoreCounterView")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl StoreCounterView {
    /// Maps the index of run directory `run_dir`'s store read-only.
    pub fn open(run_dir: &Path) -> Result<Self, StoreOpenError> {
        let path = existing_shard_dir(run_dir)?.join(INDEX_FILE);
        let index = map_ro(&path)?;
        read_index_header(&path, &index)?;
        Ok(Self { path, index })
    }

    /// The store's counters right now.
    pub fn counters(&self) -> StoreCounters {
        // SAFETY: `read_index_header` checked that the mapping holds a whole index header;
        // mappings are page-aligned, and this one lives as long as `self`.
        unsafe { index_counters(self.index.as_ptr()) }
    }
}
