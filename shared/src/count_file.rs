//! A count in a small file that one process writes and others map read-only: the two halves of
//! a run's sample-to-insert ratio ([`SampleRateLimit`](crate::SampleRateLimit)). The learner
//! writes the steps it has sampled ([`RunDir::sample_counter`](crate::RunDir::sample_counter)),
//! the replay the frames it has committed ([`RunDir::insert_counter`](crate::RunDir::insert_counter)),
//! and the collectors read both without mapping the store.
//!
//! A count file is 16 bytes: [`COUNT_FILE_MAGIC`], then the count as a native-endian u64 that
//! its writer stores atomically.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use memmap2::{MmapMut, MmapOptions};

use crate::count_file_error::CountFileError;

/// The first 8 bytes of a count file; the count follows as a native-endian u64.
pub const COUNT_FILE_MAGIC: [u8; 8] = *b"SNVCOUNT";
/// Bytes of a count file.
const COUNT_FILE_BYTES: u64 = 16;

/// The writer's map of a count file: one atomic u64 that readers in other processes
/// ([`CountView`](crate::CountView)) see at once.
pub struct CountFile {
    path: PathBuf,
    map: MmapMut,
}

impl std::fmt::Debug for CountFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CountFile")
            .field("path", &self.path)
            .field("count", &self.get())
            .finish()
    }
}

impl CountFile {
    /// Maps the count file at `path` for writing and sets it to `count`. A valid count file
    /// there is kept (its readers keep seeing it); anything else is replaced whole by a new one,
    /// written under a temporary name and renamed.
    pub fn create(path: &Path, count: u64) -> Result<Self, CountFileError> {
        if check(path).is_err() {
            let mut bytes = COUNT_FILE_MAGIC.to_vec();
            bytes.extend(count.to_ne_bytes());
            crate::write_atomic(path, &bytes).map_err(io(path))?;
        }
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(io(path))?;
        check_file(path, &file)?;
        // SAFETY: a count file has one writing process (the learner's sample count, the
        // replay's insert count: each of them runs once per run directory, under its own lock);
        // every process reads and writes its count word atomically.
        let map = unsafe { MmapOptions::new().map_mut(&file) }.map_err(io(path))?;
        check_magic(path, &map)?;
        let counter = Self {
            path: path.to_path_buf(),
            map,
        };
        counter.set(count);
        Ok(counter)
    }

    /// The count now.
    pub fn get(&self) -> u64 {
        // SAFETY: as in `word`.
        unsafe { word(self.map.as_ptr()) }.load(Ordering::Acquire)
    }

    /// Sets the count.
    pub fn set(&self, count: u64) {
        // SAFETY: as in `word`.
        unsafe { word(self.map.as_ptr()) }.store(count, Ordering::Release);
    }
}

/// The count word of a count file's mapping.
///
/// # Safety
/// `base` is the start of a mapping of a checked count file (at least `COUNT_FILE_BYTES`
/// long, page-aligned) that outlives the returned reference.
pub(crate) unsafe fn word<'a>(base: *const u8) -> &'a AtomicU64 {
    // SAFETY: bytes 8..16 of a page-aligned mapping are 8-aligned and inside it.
    unsafe { &*base.add(8).cast::<AtomicU64>() }
}

pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> CountFileError + '_ {
    move |source| CountFileError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn not_a_count_file(path: &Path, reason: String) -> CountFileError {
    CountFileError::NotACountFile {
        path: path.to_path_buf(),
        reason,
    }
}

/// The file at `path` is a count file.
fn check(path: &Path) -> Result<(), CountFileError> {
    let file = File::open(path).map_err(io(path))?;
    check_file(path, &file)?;
    let mut magic = [0u8; 8];
    std::io::Read::read_exact(&mut &file, &mut magic).map_err(io(path))?;
    check_magic(path, &magic)
}

pub(crate) fn check_file(path: &Path, file: &File) -> Result<(), CountFileError> {
    let len = file.metadata().map_err(io(path))?.len();
    if len == COUNT_FILE_BYTES {
        Ok(())
    } else {
        Err(not_a_count_file(
            path,
            format!("{len} bytes, expected {COUNT_FILE_BYTES}"),
        ))
    }
}

pub(crate) fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), CountFileError> {
    if bytes.get(..8) == Some(&COUNT_FILE_MAGIC[..]) {
        Ok(())
    } else {
        Err(not_a_count_file(path, "wrong magic".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CountView;

    #[test]
    fn readers_see_the_count_and_a_new_writer_keeps_the_file_they_map() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sampled");
        assert!(CountView::open(&path).unwrap().is_none());
        let writer = CountFile::create(&path, 640).unwrap();
        let reader = CountView::open(&path).unwrap().expect("a count file");
        assert_eq!(reader.get(), 640);
        writer.set(1280);
        assert_eq!(reader.get(), 1280);
        // A writer restarted (a learner from a checkpoint, a replay from its store) sets its
        // own count in the same file.
        drop(writer);
        let again = CountFile::create(&path, 960).unwrap();
        assert_eq!(reader.get(), 960);
        again.set(2000);
        assert_eq!(reader.get(), 2000);
    }

    #[test]
    fn a_file_that_is_not_a_count_file_is_refused_by_readers_and_replaced_by_the_writer() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sampled");
        std::fs::write(&path, b"half").unwrap();
        let e = CountView::open(&path).unwrap_err();
        assert!(e.to_string().contains("4 bytes, expected 16"), "{e}");
        std::fs::write(&path, [7u8; 16]).unwrap();
        let e = CountView::open(&path).unwrap_err();
        assert!(e.to_string().contains("wrong magic"), "{e}");
        let writer = CountFile::create(&path, 5).unwrap();
        assert_eq!(writer.get(), 5);
        assert_eq!(CountView::open(&path).unwrap().unwrap().get(), 5);
    }
}
