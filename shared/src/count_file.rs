//! The count of steps a run's learner has sampled, in a small file that it writes and the
//! collectors read: the learner's half of the run's sample-to-insert ratio
//! ([`SampleRateLimit`](sacnav_shared::SampleRateLimit)).

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use memmap2::{MmapMut, MmapOptions};

use crate::sample_counter_error::SampleCounterError;

/// The first 8 bytes of a counter file; the count follows as a native-endian u64.
pub const SAMPLE_COUNTER_MAGIC: [u8; 8] = *b"SNVSMPL1";
/// Bytes of a counter file.
const COUNTER_BYTES: u64 = 16;

/// The writer's map of a counter file (the learner's): one atomic u64 that readers in other
/// processes see at once.
pub struct SampleCounter {
    path: PathBuf,
    map: MmapMut,
}

impl std::fmt::Debug for SampleCounter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampleCounter")
            .field("path", &self.path)
            .field("sampled", &self.get())
            .finish()
    }
}

impl SampleCounter {
    /// Maps the counter at `path` for writing and sets it to `sampled`. A valid counter there
    /// is kept (its readers keep seeing it); anything else is replaced whole by a new one,
    /// written under a temporary name and renamed.
    pub fn create(path: &Path, sampled: u64) -> Result<Self, SampleCounterError> {
        if check(path).is_err() {
            let mut bytes = SAMPLE_COUNTER_MAGIC.to_vec();
            bytes.extend(sampled.to_ne_bytes());
            sacnav_shared::write_atomic(path, &bytes).map_err(io(path))?;
        }
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(io(path))?;
        check_file(path, &file)?;
        // SAFETY: the counter file belongs to this run's learner, the only process that maps it
        // writable; every process reads and writes its count word atomically.
        let map = unsafe { MmapOptions::new().map_mut(&file) }.map_err(io(path))?;
        check_magic(path, &map)?;
        let counter = Self {
            path: path.to_path_buf(),
            map,
        };
        counter.set(sampled);
        Ok(counter)
    }

    /// The count now.
    pub fn get(&self) -> u64 {
        // SAFETY: as in `word`.
        unsafe { word(self.map.as_ptr()) }.load(Ordering::Acquire)
    }

    /// Sets the count.
    pub fn set(&self, sampled: u64) {
        // SAFETY: as in `word`.
        unsafe { word(self.map.as_ptr()) }.store(sampled, Ordering::Release);
    }
}

/// The count word of a counter mapping.
///
/// # Safety
/// `base` is the start of a mapping of a checked counter file (at least `COUNTER_BYTES`
/// long, page-aligned) that outlives the returned reference.
pub(crate) unsafe fn word<'a>(base: *const u8) -> &'a AtomicU64 {
    // SAFETY: bytes 8..16 of a page-aligned mapping are 8-aligned and inside it.
    unsafe { &*base.add(8).cast::<AtomicU64>() }
}

pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> SampleCounterError + '_ {
    move |source| SampleCounterError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn not_a_counter(path: &Path, reason: String) -> SampleCounterError {
    SampleCounterError::NotACounter {
        path: path.to_path_buf(),
        reason,
    }
}

/// The file at `path` is a counter.
fn check(path: &Path) -> Result<(), SampleCounterError> {
    let file = File::open(path).map_err(io(path))?;
    check_file(path, &file)?;
    let mut magic = [0u8; 8];
    std::io::Read::read_exact(&mut &file, &mut magic).map_err(io(path))?;
    check_magic(path, &magic)
}

pub(crate) fn check_file(path: &Path, file: &File) -> Result<(), SampleCounterError> {
    let len = file.metadata().map_err(io(path))?.len();
    if len == COUNTER_BYTES {
        Ok(())
    } else {
        Err(not_a_counter(
            path,
            format!("{len} bytes, expected {COUNTER_BYTES}"),
        ))
    }
}

pub(crate) fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), SampleCounterError> {
    if bytes.get(..8) == Some(&SAMPLE_COUNTER_MAGIC[..]) {
        Ok(())
    } else {
        Err(not_a_counter(path, "wrong magic".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SampleCountView;

    #[test]
    fn readers_see_the_count_and_a_new_writer_keeps_the_file_they_map() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sampled");
        assert!(SampleCountView::open(&path).unwrap().is_none());
        let writer = SampleCounter::create(&path, 640).unwrap();
        let reader = SampleCountView::open(&path).unwrap().expect("a counter");
        assert_eq!(reader.get(), 640);
        writer.set(1280);
        assert_eq!(reader.get(), 1280);
        // A learner restarted from a checkpoint sets its own count in the same file.
        drop(writer);
        let again = SampleCounter::create(&path, 960).unwrap();
        assert_eq!(reader.get(), 960);
        again.set(2000);
        assert_eq!(reader.get(), 2000);
    }

    #[test]
    fn a_file_that_is_not_a_counter_is_refused_by_readers_and_replaced_by_the_writer() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sampled");
        std::fs::write(&path, b"half").unwrap();
        let e = SampleCountView::open(&path).unwrap_err();
        assert!(e.to_string().contains("4 bytes, expected 16"), "{e}");
        std::fs::write(&path, [7u8; 16]).unwrap();
        let e = SampleCountView::open(&path).unwrap_err();
        assert!(e.to_string().contains("wrong magic"), "{e}");
        let writer = SampleCounter::create(&path, 5).unwrap();
        assert_eq!(writer.get(), 5);
        assert_eq!(SampleCountView::open(&path).unwrap().unwrap().get(), 5);
    }
}
