//! A generated home: floors of rooms, walls with door openings, and objects.

use serde::Serialize;

use super::geometry::Rect;
use super::object::Object;
use super::room::{RoomLook, RoomType};

/// Wall thickness, metres.
pub const WALL_THICKNESS: f32 = 0.1;
/// Wall height, metres.
pub const WALL_HEIGHT: f32 = 2.5;

/// One room: a rectangle of the floor plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Room {
    /// Its type.
    pub kind: RoomType,
    /// Its extent (wall centre lines).
    pub rect: Rect,
    /// How it looks.
    pub look: RoomLook,
}

/// An opening in the wall between two rooms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Door {
    /// The two rooms it joins.
    pub rooms: [usize; 2],
    /// Centre of the opening, on the wall's centre line.
    pub center: [f32; 2],
    /// Clear width of the opening.
    pub width: f32,
    /// True when the wall runs along x (the door is passed along y).
    pub along_x: bool,
    /// A narrow door, near the robot's limit.
    pub narrow: bool,
}

impl Door {
    /// The opening as a rectangle through the wall's thickness.
    pub fn opening(&self) -> Rect {
        let (h, t) = (self.width / 2.0, WALL_THICKNESS / 2.0);
        let [x, y] = self.center;
        if self.along_x {
            Rect::new(x - h, y - t, x + h, y + t)
        } else {
            Rect::new(x - t, y - h, x + t, y + h)
        }
    }

    /// The area in front of and behind the opening that furniture must leave free.
    pub fn clearance(&self, depth: f32) -> Rect {
        let (h, d) = (self.width / 2.0 + 0.15, depth);
        let [x, y] = self.center;
        if self.along_x {
            Rect::new(x - h, y - d, x + h, y + d)
        } else {
            Rect::new(x - d, y - h, x + d, y + h)
        }
    }
}

/// A wall segment: a box of [`WALL_HEIGHT`] on this footprint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Wall {
    /// Footprint, thickness included.
    pub rect: Rect,
}

/// One floor of a home.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Floor {
    /// Floor number, from 0.
    pub index: u32,
    /// Outer extent (wall centre lines).
    pub footprint: Rect,
    /// Rooms; they tile the footprint.
    pub rooms: Vec<Room>,
    /// Door openings.
    pub doors: Vec<Door>,
    /// Wall segments (door openings left out).
    pub walls: Vec<Wall>,
    /// Furniture, goal objects and clutter.
    pub objects: Vec<Object>,
}

impl Floor {
    /// Goal classes present on this floor, ascending.
    pub fn goal_classes(&self) -> Vec<u32> {
        let mut c: Vec<u32> = self
            .objects
            .iter()
            .filter_map(|o| o.kind.goal_class())
            .collect();
        c.sort_unstable();
        c.dedup();
        c
    }

    /// Index of the room containing `p`, if any.
    pub fn room_at(&self, p: [f32; 2]) -> Option<usize> {
        self.rooms.iter().position(|r| r.rect.contains(p))
    }
}

/// Which split a home belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Seeds `0..TRAIN_END`.
    Train,
    /// Seeds `TRAIN_END..VALIDATION_END`.
    Validation,
    /// Seeds from `VALIDATION_END`: the fixed test homes (see [`Split::test_seeds`]).
    Test,
}

impl Split {
    /// First seed past the training homes.
    pub const TRAIN_END: u64 = 1_000_000;
    /// First seed past the validation homes.
    pub const VALIDATION_END: u64 = 1_100_000;
    /// Test homes: the first ones from [`Split::VALIDATION_END`] that together have 12 floors.
    pub const TEST_FLOORS: usize = 12;

    /// The split of `seed`.
    pub fn of(seed: u64) -> Split {
        if seed < Self::TRAIN_END {
            Split::Train
        } else if seed < Self::VALIDATION_END {
            Split::Validation
        } else {
            Split::Test
        }
    }

    /// Its name in reports and on the command line: `train`, `validation` or `test`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Validation => "validation",
            Split::Test => "test",
        }
    }
}

/// A generated home.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Home {
    /// The seed it was generated from.
    pub seed: u64,
    /// Its split.
    pub split: Split,
    /// Its floors (a multi-floor home's floors are separate worlds).
    pub floors: Vec<Floor>,
}
