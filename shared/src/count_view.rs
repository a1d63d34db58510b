//! A reader's view of a count file (a collector's, of the learner's and the replay's counts).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use memmap2::{Mmap, MmapOptions};

use crate::count_file::{check_file, check_magic, io, word};
use crate::count_file_error::CountFileError;

/// A reader's map of a count file ([`CountFile`](crate::CountFile)).
pub struct CountView {
    path: PathBuf,
    map: Mmap,
}

impl std::fmt::Debug for CountView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CountView")
            .field("path", &self.path)
            .field("count", &self.get())
            .finish()
    }
}

impl CountView {
    /// Maps the count file at `path` read-only; `None` while there is none (its writer has not
    /// started).
    pub fn open(path: &Path) -> Result<Option<Self>, CountFileError> {
        let file = match File::open(path) {
            Ok(file) => file,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io(path)(e)),
        };
        check_file(path, &file)?;
        // SAFETY: read-only mapping of a 16-byte count file; its writer stores the count word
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
