//! JSON-lines files: one JSON object a line, appended while a run goes on.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Why a JSON-lines file could not be read or appended to.
#[derive(Debug, thiserror::Error)]
pub enum JsonLinesError {
    /// The file or its directory could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A complete line is not the JSON object expected.
    #[error("{path}, line {line}: {source}")]
    Line {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// The value could not be written as JSON.
    #[error("{path}: encoding a line: {source}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

/// Appends `value` to `path` as one line (the file and its directory are created if needed).
/// The line is written with one `write` call, so a reader sees it whole or, after a crash,
/// as a last line without its newline (which [`read_json_lines`] leaves out).
pub fn append_json_line<T: Serialize>(path: &Path, value: &T) -> Result<(), JsonLinesError> {
    let io = |source| JsonLinesError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut line = serde_json::to_string(value).map_err(|source| JsonLinesError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    line.push('\n');
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(io)?;
    file.write_all(line.as_bytes()).map_err(io)
}

/// Every complete line of `path`, in order; a missing file has none. A last line without its
/// newline (cut short by a crash) is left out; any other line that is not a `T` is an error
/// naming it.
pub fn read_json_lines<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>, JsonLinesError> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(JsonLinesError::Io {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    let complete = match text.rfind('\n') {
        Some(end) => &text[..end],
        None => "",
    };
    complete
        .split('\n')
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| JsonLinesError::Line {
                path: path.to_path_buf(),
                line: i + 1,
                source,
            })
        })
        .collect()
}
