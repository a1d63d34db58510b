//! `sacnav-sim home`: a generated home drawn top-down, and what it holds.

use std::path::Path;
use std::time::Instant;

use sacnav_shared::{GOAL_CLASSES, HomeConfig};
use serde::Serialize;

use crate::home::{HomePngError, Split, generate_home, write_home_png};

/// One floor of a [`HomeSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloorSummary {
    /// Floor index.
    pub index: u32,
    /// Footprint area, m².
    pub area_m2: f32,
    /// Room types, in order.
    pub rooms: Vec<&'static str>,
    /// Doors.
    pub doors: usize,
    /// Doors near the robot's width limit.
    pub narrow_doors: usize,
    /// Objects (goal objects and furniture).
    pub objects: usize,
    /// Goal classes present.
    pub goal_classes: Vec<&'static str>,
}

/// What `sacnav-sim home` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HomeSummary {
    /// The home's seed.
    pub seed: u64,
    /// Its split.
    pub split: Split,
    /// Its floors.
    pub floors: Vec<FloorSummary>,
    /// Generation time, ms.
    pub generate_ms: f64,
    /// The picture written.
    pub png: String,
}

/// Generates home `seed`, draws it into `png` and summarises it.
pub fn home_summary(
    seed: u64,
    config: &HomeConfig,
    png: &Path,
) -> Result<HomeSummary, HomePngError> {
    let start = Instant::now();
    let home = generate_home(seed, config);
    let generated = start.elapsed();
    write_home_png(&home, png)?;
    let floors = home
        .floors
        .iter()
        .map(|f| FloorSummary {
            index: f.index,
            area_m2: f.footprint.area(),
            rooms: f.rooms.iter().map(|r| r.kind.name()).collect(),
            doors: f.doors.len(),
            narrow_doors: f.doors.iter().filter(|d| d.narrow).count(),
            objects: f.objects.len(),
            goal_classes: f
                .goal_classes()
                .iter()
                .map(|&c| GOAL_CLASSES[c as usize])
                .collect(),
        })
        .collect();
    Ok(HomeSummary {
        seed,
        split: home.split,
        floors,
        generate_ms: generated.as_secs_f64() * 1e3,
        png: png.display().to_string(),
    })
}
