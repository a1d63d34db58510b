//! A floor's navigation grid with its distance fields, computed once per goal class.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use super::distance_field::DistanceField;
use super::floor::Floor;
use super::nav_grid::NavGrid;

/// The navigation data of one floor: its grid, and a cache of distance fields by goal class.
#[derive(Debug)]
pub struct FloorNav {
    /// The navigation grid.
    pub grid: NavGrid,
    fields: Mutex<HashMap<u32, Arc<DistanceField>>>,
}

impl FloorNav {
    /// Builds the grid of `floor`.
    pub fn new(floor: &Floor) -> Self {
        Self {
            grid: NavGrid::build(floor),
            fields: Mutex::new(HashMap::new()),
        }
    }

    /// The distance field of `class`, computed on first use.
    pub fn field(&self, floor: &Floor, class: u32) -> Arc<DistanceField> {
        let mut fields = self
            .fields
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        Arc::clone(
            fields
                .entry(class)
                .or_insert_with(|| Arc::new(DistanceField::compute(&self.grid, floor, class))),
        )
    }
}
