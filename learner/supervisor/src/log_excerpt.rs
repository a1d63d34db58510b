//! The lines of a process's log worth showing when it keeps dying.

use std::path::Path;

use crate::json_tail::read_tail;

/// How much of a log's end is read for its excerpt.
const TAIL_BYTES: u64 = 256 * 1024;

/// Whether `line` reports an error: a word `error`, `Error` or `ERROR` at the line's start or
/// after white space, followed by `:` or `[` (`error: …`, `Error: …`, `error[E0…]`); a
/// record of level `ERROR` as sacnav's processes write them (` ERROR replay: …`, or
/// `"level":"ERROR"` in JSON); or a panic.
pub fn is_error_line(line: &str) -> bool {
    if line.contains("panicked at") || line.contains("\"level\":\"ERROR\"") {
        return true;
    }
    if line
        .split_whitespace()
        .nth(1)
        .is_some_and(|level| level == "ERROR")
        && line
            .split_whitespace()
            .next()
            .is_some_and(|t| t.starts_with("20"))
    {
        return true;
    }
    ["error", "Error", "ERROR"].iter().any(|word| {
        line.match_indices(word).any(|(at, _)| {
            let before_ok = line[..at]
                .chars()
                .next_back()
                .is_none_or(char::is_whitespace);
            let after_ok = matches!(line[at + word.len()..].chars().next(), Some(':' | '['));
            before_ok && after_ok
        })
    })
}

/// What to show of a log whose process crash-loops: its last three distinct error lines
/// (of the last twenty), or its last eight lines when none reports an error.
pub fn crash_excerpt(text: &str) -> Vec<String> {
    let errors: Vec<&str> = text.lines().filter(|l| is_error_line(l)).collect();
    let recent = &errors[errors.len().saturating_sub(20)..];
    let mut distinct: Vec<&str> = Vec::new();
    for line in recent {
        if !distinct.contains(line) {
            distinct.push(line);
        }
    }
    let shown = if distinct.is_empty() {
        last_lines(text, 8)
    } else {
        distinct[distinct.len().saturating_sub(3)..].to_vec()
    };
    shown.into_iter().map(str::to_string).collect()
}

/// The last `n` lines of `text`.
pub fn last_lines(text: &str, n: usize) -> Vec<&str> {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].to_vec()
}

/// The end of the file at `path` (its last 256 KiB) as text, lossily decoded; empty when it
/// cannot be read.
pub fn read_log_tail(path: &Path) -> String {
    let Ok(mut file) = std::fs::File::open(path) else {
        return String::new();
    };
    let Ok((start, bytes)) = read_tail(&mut file, TAIL_BYTES) else {
        return String::new();
    };
    let text = String::from_utf8_lossy(&bytes).into_owned();
    if start > 0 {
        // The first line is cut: drop it.
        text.split_once('\n')
            .map_or_else(String::new, |(_, rest)| rest.to_string())
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_lines_are_told_from_lines_that_only_mention_errors() {
        for line in [
            "Error: no Vulkan adapter found",
            "collector: error: the layout differs",
            "error[E0433]: failed to resolve",
            "  ERROR: out of memory",
            "thread 'main' panicked at src/main.rs:3:5:",
            "2026-12-22T04:32:45.075121Z ERROR collector id=0: no Vulkan adapter found",
            r#"{"process":"replay","timestamp":"2026-12-22T04:32:45Z","level":"ERROR","fields":{}}"#,
        ] {
            assert!(is_error_line(line), "{line}");
        }
        for line in [
            "replay: 0 invalid, no errors so far",
            "mean_error: 0.5",
            "terror: none",
            "errors: 0",
            "2026-12-22T04:32:45.075121Z  WARN replay: ERROR counts are 0",
            r#"{"process":"replay","level":"INFO","fields":{"message":"level ERROR"}}"#,
            "",
        ] {
            assert!(!is_error_line(line), "{line}");
        }
    }

    #[test]
    fn the_excerpt_is_the_last_three_distinct_errors_or_else_the_last_eight_lines() {
        let log = "starting\nError: A\nnoise\nError: B\nError: A\nError: C\nError: D\nError: D\n";
        assert_eq!(crash_excerpt(log), ["Error: B", "Error: C", "Error: D"]);
        let quiet: String = (0..12).map(|i| format!("line {i}\n")).collect();
        let shown = crash_excerpt(&quiet);
        assert_eq!(shown.len(), 8);
        assert_eq!(shown[0], "line 4");
        assert_eq!(shown[7], "line 11");
        assert!(crash_excerpt("").is_empty());
    }

    #[test]
    fn a_long_log_is_read_from_its_end_without_a_cut_first_line() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("x.log");
        let line = "x".repeat(99);
        let mut text = String::new();
        for i in 0..5000 {
            text.push_str(&format!("{i:05} {line}\n"));
        }
        std::fs::write(&path, &text).expect("write");
        let tail = read_log_tail(&path);
        assert!(tail.len() <= TAIL_BYTES as usize);
        assert!(tail.ends_with(&format!("04999 {line}\n")));
        let first = tail.lines().next().expect("a line");
        assert_eq!(first.len(), 5 + 1 + 99, "cut line kept: {first:?}");
        assert_eq!(read_log_tail(&dir.path().join("missing.log")), "");
    }
}
