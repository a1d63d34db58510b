//! A TensorBoard event file that sacnav processes append scalars to, next to their JSON lines.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::event_file_error::EventFileError;
use crate::event_record::{EventRecord, intact_records};
use crate::unix_time::now_unix_s;

/// An event file (`events.out.tfevents.*`) that `tensorboard --logdir` reads.
///
/// Every event is one `write` to a file opened for appending, under an exclusive lock, so
/// several processes may append to one file (the report's short-lived steps do). A file whose
/// last record was cut short (a process killed while writing, a full disk) is truncated to its
/// intact records when it is opened, so that the records after it are read too.
///
/// ```
/// use sacnav_shared::EventFile;
///
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("learner").join(EventFile::NAME);
/// let mut events = EventFile::open(&path).unwrap();
/// events.write_scalars(100, &[("learner/alpha", 0.2), ("learner/entropy", 1.1)]).unwrap();
/// assert_eq!(EventFile::read(&path).unwrap().len(), 2); // the version, then the scalars
/// ```
#[derive(Debug)]
pub struct EventFile {
    path: PathBuf,
    file: File,
}

impl EventFile {
    /// The file name every sacnav event file has: TensorBoard reads files whose name holds
    /// `tfevents`, in the order of their names, and only the last one of a directory as it
    /// grows, so each directory has one, which every start appends to.
    pub const NAME: &'static str = "events.out.tfevents.0.sacnav";

    /// Opens the event file at `path` for appending (its directory and the file are created
    /// if needed; a new file starts with the version event).
    pub fn open(path: &Path) -> Result<Self, EventFileError> {
        let err = |source| EventFileError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(err)?;
        }
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(path)
            .map_err(err)?;
        file.lock().map_err(err)?;
        let mut bytes = Vec::new();
        file.seek(SeekFrom::Start(0)).map_err(err)?;
        file.read_to_end(&mut bytes).map_err(err)?;
        let (_, intact) = intact_records(&bytes);
        if intact < bytes.len() {
            tracing::warn!(
                "{}: {} bytes after its last intact record removed",
                path.display(),
                bytes.len() - intact
            );
            file.set_len(intact as u64).map_err(err)?;
        }
        if intact == 0 {
            file.write_all(&EventRecord::version(now_unix_s()).encode())
                .map_err(err)?;
        }
        file.unlock().map_err(err)?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one event with `scalars` (tag, value) at `step`, stamped with the time now.
    /// Values are stored as `f32`, as TensorBoard's scalars are.
    pub fn write_scalars<S: AsRef<str>>(
        &mut self,
        step: u64,
        scalars: &[(S, f64)],
    ) -> Result<(), EventFileError> {
        let record = EventRecord {
            wall_time: now_unix_s(),
            step: i64::try_from(step).unwrap_or(i64::MAX),
            file_version: None,
            scalars: scalars
                .iter()
                .map(|(tag, v)| (tag.as_ref().to_owned(), *v as f32))
                .collect(),
        }
        .encode();
        let err = |source| EventFileError::Io {
            path: self.path.clone(),
            source,
        };
        self.file.lock().map_err(err)?;
        let written = self.file.write_all(&record);
        self.file.unlock().map_err(err)?;
        written.map_err(err)
    }

    /// Every intact event of the file at `path`, in order.
    pub fn read(path: &Path) -> Result<Vec<EventRecord>, EventFileError> {
        let bytes = std::fs::read(path).map_err(|source| EventFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(intact_records(&bytes)
            .0
            .into_iter()
            .filter_map(EventRecord::decode_proto)
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reopened_file_drops_a_torn_tail_and_keeps_its_records() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(EventFile::NAME);
        let mut events = EventFile::open(&path).unwrap();
        events.write_scalars(1, &[("a/x", 1.0)]).unwrap();
        events.write_scalars(2, &[("a/x", 2.0)]).unwrap();
        drop(events);
        // A third record cut short, as a process killed in its write leaves it.
        let third = EventRecord {
            wall_time: 12.0,
            step: 3,
            file_version: None,
            scalars: vec![("a/x".into(), 3.0)],
        }
        .encode();
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&third[..third.len() / 2]).unwrap();
        drop(f);
        let mut events = EventFile::open(&path).unwrap();
        events.write_scalars(4, &[("a/x", 4.0)]).unwrap();
        let read = EventFile::read(&path).unwrap();
        let steps: Vec<i64> = read.iter().map(|e| e.step).collect();
        // One version event (a reopened file gets no second), then every whole record.
        assert_eq!(steps, [0, 1, 2, 4]);
        assert_eq!(read[0].file_version.as_deref(), Some("brain.Event:2"));
        assert_eq!(read[3].scalars, [("a/x".to_owned(), 4.0)]);
        assert_eq!(
            std::fs::read(&path).unwrap().len(),
            intact_records(&std::fs::read(&path).unwrap()).1
        );
    }

    #[test]
    fn two_writers_of_one_file_interleave_whole_records() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(EventFile::NAME);
        let threads: Vec<_> = (0..2u64)
            .map(|w| {
                let path = path.clone();
                std::thread::spawn(move || {
                    let mut events = EventFile::open(&path).unwrap();
                    for i in 0..500u64 {
                        let tag = format!("writer{w}/value");
                        events.write_scalars(i, &[(&tag, i as f64)]).unwrap();
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        let read = EventFile::read(&path).unwrap();
        assert_eq!(read.iter().filter(|e| e.file_version.is_some()).count(), 1);
        for w in 0..2 {
            let tag = format!("writer{w}/value");
            let steps: Vec<i64> = read
                .iter()
                .filter(|e| e.scalars.first().is_some_and(|(t, _)| *t == tag))
                .map(|e| e.step)
                .collect();
            assert_eq!(steps, (0..500).collect::<Vec<i64>>());
        }
    }
}
