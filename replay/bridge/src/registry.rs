//! The import's table of exports: who carries which collector ids.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::id_range::IdRange;
use crate::registration::{RegisterError, Registration};

/// How long an admitted export may take to declare its liveliness token.
const TOKEN_GRACE: Duration = Duration::from_secs(10);

#[derive(Debug, Clone)]
struct Entry {
    /// Its liveliness token is up.
    live: bool,
    admitted: Instant,
}

/// One export as the import sees it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ExportEntry {
    /// The export's name.
    pub name: String,
    /// Its ids.
    pub ids: IdRange,
    /// Whether its liveliness token is up (false: admitted, token not seen yet).
    pub live: bool,
}

/// Exports admitted by the import, keyed by name and ids. An export is admitted by a
/// registration that overlaps no other, then kept while its liveliness token lives (zenoh
/// removes the token when its session ends, so a dead export frees its ids).
#[derive(Debug, Default)]
pub struct Registry {
    exports: BTreeMap<(String, IdRange), Entry>,
}

impl Registry {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// The export other than (`name`, `ids`) that carries some of `ids`.
    fn overlap(&self, name: &str, ids: IdRange) -> Option<RegisterError> {
        self.exports
            .keys()
            .find(|(n, i)| i.overlaps(&ids) && (n != name || *i != ids))
            .map(|(other, other_ids)| RegisterError::Overlap {
                ids,
                other: other.clone(),
                other_ids: *other_ids,
            })
    }

    /// Admits `reg` unless its ids overlap another export's. The same export asking again
    /// before its token came is admitted again; while its token is still up (a restart the
    /// import has not seen the end of) it is asked to wait.
    pub fn admit(&mut self, reg: &Registration, now: Instant) -> Result<(), RegisterError> {
        self.expire(now);
        if let Some(e) = self.overlap(&reg.name, reg.ids) {
            return Err(e);
        }
        let key = (reg.name.clone(), reg.ids);
        if self.exports.get(&key).is_some_and(|e| e.live) {
            return Err(RegisterError::StillConnected {
                name: reg.name.clone(),
                ids: reg.ids,
            });
        }
        self.exports.insert(
            key,
            Entry {
                live: false,
                admitted: now,
            },
        );
        Ok(())
    }

    /// Export `name`'s token for `ids` is up (seen at start-up or after the import
    /// restarted: it is admitted unless it overlaps another, which is returned).
    pub fn token_up(
        &mut self,
        name: &str,
        ids: IdRange,
        now: Instant,
    ) -> Result<(), RegisterError> {
        if let Some(e) = self.overlap(name, ids) {
            return Err(e);
        }
        self.exports
            .entry((name.to_string(), ids))
            .or_insert(Entry {
                live: true,
                admitted: now,
            })
            .live = true;
        Ok(())
    }

    /// Export `name`'s token for `ids` is gone: its ids are free. True if it was admitted.
    pub fn token_down(&mut self, name: &str, ids: IdRange) -> bool {
        self.exports.remove(&(name.to_string(), ids)).is_some()
    }

    /// Forgets admitted exports whose token never came.
    pub fn expire(&mut self, now: Instant) {
        self.exports
            .retain(|_, e| e.live || now.duration_since(e.admitted) < TOKEN_GRACE);
    }

    /// The export that carries collector `id`, if any.
    pub fn owner_of(&self, id: u32) -> Option<&str> {
        self.exports
            .keys()
            .find(|(_, ids)| ids.contains(id))
            .map(|(name, _)| name.as_str())
    }

    /// Every admitted export.
    pub fn entries(&self) -> Vec<ExportEntry> {
        self.exports
            .iter()
            .map(|((name, ids), e)| ExportEntry {
                name: name.clone(),
                ids: *ids,
                live: e.live,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg(name: &str, ids: &str) -> Registration {
        Registration {
            name: name.to_string(),
            ids: ids.parse().unwrap(),
            layout_hash: 1,
        }
    }

    #[test]
    fn overlapping_exports_are_refused_and_a_dead_one_frees_its_ids() {
        let t = Instant::now();
        let mut r = Registry::new();
        r.admit(&reg("a", "64..128"), t).unwrap();
        r.admit(&reg("b", "128..130"), t).unwrap();
        let err = r.admit(&reg("c", "100..140"), t).unwrap_err();
        assert!(
            matches!(&err, RegisterError::Overlap { other, .. } if other == "a"),
            "{err}"
        );
        assert!(err.to_string().contains("64..128"), "{err}");
        assert_eq!(r.owner_of(70), Some("a"));
        assert_eq!(r.owner_of(129), Some("b"));
        assert_eq!(r.owner_of(5), None);

        r.token_up("a", "64..128".parse().unwrap(), t).unwrap();
        // A restart of "a" before its old token is seen gone: ask again later.
        assert!(r.admit(&reg("a", "64..128"), t).unwrap_err().is_transient());
        assert!(r.token_down("a", "64..128".parse().unwrap()));
        assert_eq!(r.owner_of(70), None);
        r.admit(&reg("c", "100..110"), t).unwrap();

        // The same name with other, overlapping ids (two exports on hosts of one name) is
        // refused; with ids of its own it is another export.
        assert!(matches!(
            r.admit(&reg("c", "105..120"), t),
            Err(RegisterError::Overlap { .. })
        ));
        r.admit(&reg("c", "110..120"), t).unwrap();
        assert_eq!(r.owner_of(115), Some("c"));
        assert_eq!(r.owner_of(105), Some("c"));

        // "b" never declared its token: its ids are freed after the grace.
        r.expire(t + TOKEN_GRACE + Duration::from_secs(1));
        assert_eq!(r.owner_of(129), None);
        assert_eq!(r.owner_of(105), None, "c's tokens never came either");

        // Tokens seen after an import restart admit their exports, unless they overlap.
        let mut r = Registry::new();
        r.token_up("a", "0..8".parse().unwrap(), t).unwrap();
        assert!(r.token_up("b", "4..9".parse().unwrap(), t).is_err());
        assert_eq!(r.entries().len(), 1);
    }
}
