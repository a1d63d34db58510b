//! The range of collector ids one export carries.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Why a collector-id range was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IdRangeError {
    /// The text is not `FIRST..END`.
    #[error("{0:?} is not a collector-id range: write FIRST..END, e.g. 64..128 (END excluded)")]
    Syntax(String),
    /// The range holds no id.
    #[error("the collector-id range {first}..{end} is empty: END must be above FIRST")]
    Empty {
        /// First id.
        first: u32,
        /// One past the last id.
        end: u32,
    },
}

/// Collector ids `first..end` (end excluded): the ids one export owns. Ids stay unique across
/// machines because the import refuses an export whose range overlaps another's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct IdRange {
    first: u32,
    end: u32,
}

impl IdRange {
    /// The ids `first..end`; an error if that holds none.
    pub fn new(first: u32, end: u32) -> Result<Self, IdRangeError> {
        if end <= first {
            return Err(IdRangeError::Empty { first, end });
        }
        Ok(Self { first, end })
    }

    /// The first id.
    pub fn first(&self) -> u32 {
        self.first
    }

    /// One past the last id.
    pub fn end(&self) -> u32 {
        self.end
    }

    /// How many ids the range holds.
    pub fn len(&self) -> u32 {
        self.end - self.first
    }

    /// Always false: a range holds at least one id.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Whether `id` is in the range.
    pub fn contains(&self, id: u32) -> bool {
        (self.first..self.end).contains(&id)
    }

    /// Whether the two ranges share an id.
    pub fn overlaps(&self, other: &IdRange) -> bool {
        self.first < other.end && other.first < self.end
    }
}

impl fmt::Display for IdRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.first, self.end)
    }
}

impl FromStr for IdRange {
    type Err = IdRangeError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || IdRangeError::Syntax(s.to_string());
        let (first, end) = s.trim().split_once("..").ok_or_else(syntax)?;
        let first = first.trim().parse().map_err(|_| syntax())?;
        let end = end.trim().parse().map_err(|_| syntax())?;
        Self::new(first, end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_overlap_as_half_open_intervals() {
        let a: IdRange = "0..8".parse().unwrap();
        let b: IdRange = "8..16".parse().unwrap();
        let c: IdRange = " 7 .. 9 ".parse().unwrap();
        assert_eq!((a.first(), a.end(), a.len()), (0, 8, 8));
        assert!(!a.overlaps(&b) && !b.overlaps(&a));
        assert!(a.overlaps(&c) && c.overlaps(&b) && b.overlaps(&c));
        assert!(a.contains(7) && !a.contains(8));
        assert_eq!(c.to_string(), "7..9");
        assert_eq!(
            "5..5".parse::<IdRange>(),
            Err(IdRangeError::Empty { first: 5, end: 5 })
        );
        for bad in ["", "3", "a..4", "1..", "-1..3", "1...3"] {
            assert!(
                matches!(bad.parse::<IdRange>(), Err(IdRangeError::Syntax(_))),
                "{bad:?}"
            );
        }
    }
}
