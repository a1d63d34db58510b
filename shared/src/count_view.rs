//! A collector's read-only view of the learner's sample counter.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use memmap2::{Mmap, MmapOptions};

use crate::sample_counter::{check_file, check_magic, io, word};
use crate::sample_counter_error::SampleCounterError;

/// A reader's map of a counter file (a collector's).
pub struct SampleCountView {
    path: PathBuf,
    map: Mmap,
}

impl std::fmt::Debug for SampleCountView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampleCountView")
            .field("path", &self.path)
            .field("sampled", &self.get())
            .finish()
    }
}

impl SampleCountView {
    /// Maps the counter at `path` read-only; `None` while there is none (the learner has not
    /// started).
    pub fn open(path: &Path) -> Result<Option<Self>, SampleCounterError> {
        let file = match File::open(path) {
            Ok(file) => file,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io(path)(e)),
        };
        check_file(path, &file)?;
        // SAFETY: read-only mapping of a 16-byte counter; its writer stores the count word
        // atomically and never shrinks the file (a replacement is a new file, renamed).
        let map = unsafe { MmapOptions::new().map(&file) }.map_err(io(path))?;
        check_magic(path, &map)?;
        Ok(Some(Self {
            path: path.to_path_buf(),
            map,
        }))
    }

    /// The count now.
    pub fn get(&self) -> u64 {
        // SAFETY: as in `word`; only `load` is called, which is sound on read-only memory
        // (std::sync::atomic, "Atomic accesses to read-only memory").
        unsafe { word(self.map.as_ptr()) }.load(Ordering::Acquire)
    }
}
