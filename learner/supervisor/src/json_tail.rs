//! The newest record of a JSON-lines file, read from its end.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use serde::de::DeserializeOwned;

/// The first window read from the end; doubled until it holds a whole line.
const FIRST_WINDOW: u64 = 16 * 1024;

/// The last complete line of the file at `path` (a line still being written, without its
/// newline, is not complete), read from the end so that a long file costs no more than a
/// short one. `None` when the file is missing, empty or holds no complete line.
pub fn last_line(path: &Path) -> Option<String> {
    let mut file = std::fs::File::open(path).ok()?;
    let mut window = FIRST_WINDOW;
    loop {
        let (start, bytes) = read_tail(&mut file, window).ok()?;
        // Only what ends with a newline is complete.
        let end = bytes.iter().rposition(|&b| b == b'\n')?;
        let complete = &bytes[..end];
        match complete.iter().rposition(|&b| b == b'\n') {
            Some(at) => return line_of(&complete[at + 1..]),
            None if start == 0 => return line_of(complete),
            None => window *= 2,
        }
    }
}

/// The last `window` bytes of `file` (all of it when shorter), with the offset they start at.
pub(crate) fn read_tail(file: &mut std::fs::File, window: u64) -> std::io::Result<(u64, Vec<u8>)> {
    let len = file.metadata()?.len();
    let start = len.saturating_sub(window);
    file.seek(SeekFrom::Start(start))?;
    let mut bytes = Vec::with_capacity((len - start) as usize);
    file.read_to_end(&mut bytes)?;
    Ok((start, bytes))
}

/// `bytes` as a line of text, `None` when blank.
fn line_of(bytes: &[u8]) -> Option<String> {
    let line = String::from_utf8_lossy(bytes).trim().to_string();
    (!line.is_empty()).then_some(line)
}

/// The last complete line of the file at `path` parsed as a `T`; `None` when there is none
/// or it is not a `T`.
pub fn last_record<T: DeserializeOwned>(path: &Path) -> Option<T> {
    serde_json::from_str(&last_line(path)?).ok()
}

/// The whole file at `path` parsed as a `T` (a status file rewritten whole); `None` when it is
/// missing or not a `T`.
pub fn read_record<T: DeserializeOwned>(path: &Path) -> Option<T> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_complete_line_is_found_in_short_and_long_files() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("m.jsonl");
        assert_eq!(last_line(&path), None);
        std::fs::write(&path, "").expect("write");
        assert_eq!(last_line(&path), None);
        std::fs::write(&path, "{\"a\":1}\n").expect("write");
        assert_eq!(last_line(&path).as_deref(), Some("{\"a\":1}"));
        // A half-written line is not read.
        std::fs::write(&path, "{\"a\":1}\n{\"a\":2}\n{\"a\":").expect("write");
        assert_eq!(last_line(&path).as_deref(), Some("{\"a\":2}"));
        // A last line longer than the first window.
        let long = format!("{{\"s\":\"{}\"}}", "y".repeat(100_000));
        let mut text = "{\"a\":1}\n".repeat(10_000);
        text.push_str(&long);
        text.push('\n');
        std::fs::write(&path, &text).expect("write");
        assert_eq!(last_line(&path).as_deref(), Some(long.as_str()));
    }

    #[test]
    fn records_parse_into_their_type_or_not_at_all() {
        #[derive(Debug, PartialEq, serde::Deserialize)]
        struct A {
            a: u32,
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("m.jsonl");
        std::fs::write(&path, "{\"a\":1}\n{\"a\":7,\"extra\":true}\n").expect("write");
        assert_eq!(last_record::<A>(&path), Some(A { a: 7 }));
        std::fs::write(&path, "{\"b\":1}\n").expect("write");
        assert_eq!(last_record::<A>(&path), None);
        std::fs::write(&path, "{\"a\":3}").expect("write");
        assert_eq!(read_record::<A>(&path), Some(A { a: 3 }));
    }
}
