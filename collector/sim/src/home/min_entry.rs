//! A grid cell keyed by a distance, ordered so that `BinaryHeap` pops the smallest first: the
//! open list of the distance field's Dijkstra and of the shortest-path search.

use std::cmp::Ordering;

/// `(key, cell index)`: the smallest key first, ties by the smaller index.
#[derive(Debug, PartialEq)]
pub(super) struct MinEntry(pub(super) f32, pub(super) usize);

impl Eq for MinEntry {}

impl PartialOrd for MinEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for MinEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}
