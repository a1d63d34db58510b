//! The zenoh key expressions of one run's bridges.

use crate::id_range::IdRange;

/// Why a run or export name cannot be part of a zenoh key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} {name:?} must be 1 to 64 letters, digits, '.', '-' or '_'")]
pub struct NameError {
    /// What the name names (`run name`, `export name`).
    pub what: &'static str,
    /// The name.
    pub name: String,
}

/// Checks that `name` can be one chunk of a zenoh key expression.
pub fn check_name(what: &'static str, name: &str) -> Result<(), NameError> {
    let ok = (1..=64).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'));
    if ok {
        Ok(())
    } else {
        Err(NameError {
            what,
            name: name.to_string(),
        })
    }
}

/// The keys under `sacnav/<run>/`: `frames/<collector id>` (one frame a put: header then body
/// bytes, unchanged), `weights` (the import's queryable of the newest policy weights),
/// `register` (the import's queryable that admits an export's id range) and
/// `exports/<name>/<first>-<end>` (an export's liveliness token while it is connected).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BridgeKeys {
    root: String,
}

impl BridgeKeys {
    /// The keys of run `run` (both bridges of a run must use the same name).
    pub fn new(run: &str) -> Result<Self, NameError> {
        check_name("run name", run)?;
        Ok(Self {
            root: format!("sacnav/{run}"),
        })
    }

    /// Collector `id`'s frames.
    pub fn frames(&self, id: u32) -> String {
        format!("{}/frames/{id}", self.root)
    }

    /// Every collector's frames.
    pub fn all_frames(&self) -> String {
        format!("{}/frames/*", self.root)
    }

    /// The collector id of a frames key of this run.
    pub fn collector_id_of(&self, key: &str) -> Option<u32> {
        key.strip_prefix(&self.root)?
            .strip_prefix("/frames/")?
            .parse()
            .ok()
    }

    /// The newest policy weights.
    pub fn weights(&self) -> String {
        format!("{}/weights", self.root)
    }

    /// Where exports ask to be admitted.
    pub fn register(&self) -> String {
        format!("{}/register", self.root)
    }

    /// The liveliness token of export `name` carrying `ids`.
    pub fn export_token(&self, name: &str, ids: IdRange) -> String {
        format!("{}/exports/{name}/{}-{}", self.root, ids.first(), ids.end())
    }

    /// Every export's liveliness token.
    pub fn all_exports(&self) -> String {
        format!("{}/exports/*/*", self.root)
    }

    /// The export name and id range of a liveliness token of this run.
    pub fn export_of_token(&self, key: &str) -> Option<(String, IdRange)> {
        let rest = key.strip_prefix(&self.root)?.strip_prefix("/exports/")?;
        let (name, range) = rest.split_once('/')?;
        let (first, end) = range.split_once('-')?;
        let ids = IdRange::new(first.parse().ok()?, end.parse().ok()?).ok()?;
        Some((name.to_string(), ids))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_names_are_checked() {
        let keys = BridgeKeys::new("lab-1").unwrap();
        assert_eq!(keys.frames(70), "sacnav/lab-1/frames/70");
        assert_eq!(keys.collector_id_of("sacnav/lab-1/frames/70"), Some(70));
        assert_eq!(keys.collector_id_of("sacnav/lab-2/frames/70"), None);
        assert_eq!(keys.collector_id_of("sacnav/lab-1/frames/x"), None);
        let ids = IdRange::new(64, 128).unwrap();
        let token = keys.export_token("host.a", ids);
        assert_eq!(token, "sacnav/lab-1/exports/host.a/64-128");
        assert_eq!(
            keys.export_of_token(&token),
            Some(("host.a".to_string(), ids))
        );
        for bad in ["", "a/b", "a*", "with space", &"x".repeat(65)] {
            assert!(BridgeKeys::new(bad).is_err(), "{bad:?}");
        }
    }
}
