//! Furniture and goal objects.

use serde::Serialize;

use super::room::RoomType;
use sacnav_shared::GOAL_CLASSES;

/// Goal class indices (into `sacnav_shared::GOAL_CLASSES`).
pub mod goal {
    /// bed
    pub const BED: u32 = 0;
    /// chair
    pub const CHAIR: u32 = 1;
    /// microwave
    pub const MICROWAVE: u32 = 2;
    /// refrigerator
    pub const REFRIGERATOR: u32 = 3;
    /// table
    pub const TABLE: u32 = 4;
    /// toilet
    pub const TOILET: u32 = 5;
    /// oven
    pub const OVEN: u32 = 6;
    /// tv
    pub const TV: u32 = 7;
    /// sofa
    pub const SOFA: u32 = 8;
}

/// What an object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// An object of a goal class.
    Goal(u32),
    /// A kitchen counter (microwaves stand on one).
    Counter,
    /// A low cabinet (TVs stand on one).
    TvStand,
    /// A potted plant.
    Plant,
    /// A tall shelf.
    Shelf,
    /// A storage box.
    Crate,
}

impl ObjectKind {
    /// Clutter kinds placed freely.
    pub const CLUTTER: [ObjectKind; 3] = [ObjectKind::Plant, ObjectKind::Shelf, ObjectKind::Crate];

    /// Short name for labels.
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Goal(c) => GOAL_CLASSES.get(c as usize).copied().unwrap_or("goal"),
            ObjectKind::Counter => "counter",
            ObjectKind::TvStand => "stand",
            ObjectKind::Plant => "plant",
            ObjectKind::Shelf => "shelf",
            ObjectKind::Crate => "crate",
        }
    }

    /// Goal class, if it is a goal object.
    pub fn goal_class(self) -> Option<u32> {
        match self {
            ObjectKind::Goal(c) => Some(c),
            _ => None,
        }
    }

    /// Size: width along the wall it stands against, depth away from it, height (metres).
    pub fn size(self) -> [f32; 3] {
        match self {
            ObjectKind::Goal(goal::BED) => [1.6, 2.0, 0.55],
            ObjectKind::Goal(goal::CHAIR) => [0.5, 0.5, 0.9],
            ObjectKind::Goal(goal::MICROWAVE) => [0.5, 0.38, 0.3],
            ObjectKind::Goal(goal::REFRIGERATOR) => [0.75, 0.7, 1.8],
            ObjectKind::Goal(goal::TABLE) => [1.4, 0.9, 0.75],
            ObjectKind::Goal(goal::TOILET) => [0.4, 0.7, 0.8],
            ObjectKind::Goal(goal::OVEN) => [0.6, 0.6, 0.9],
            ObjectKind::Goal(goal::TV) => [1.1, 0.12, 0.65],
            ObjectKind::Goal(_) => [1.9, 0.9, 0.85],
            ObjectKind::Counter => [1.2, 0.6, 0.9],
            ObjectKind::TvStand => [1.3, 0.4, 0.5],
            ObjectKind::Plant => [0.4, 0.4, 1.1],
            ObjectKind::Shelf => [0.9, 0.35, 1.8],
            ObjectKind::Crate => [0.5, 0.5, 0.5],
        }
    }

    /// Flat colour (top-down drawing; the renderer's base colour).
    pub fn rgb(self) -> [u8; 3] {
        match self {
            ObjectKind::Goal(goal::BED) => [200, 60, 60],
            ObjectKind::Goal(goal::CHAIR) => [230, 140, 30],
            ObjectKind::Goal(goal::MICROWAVE) => [60, 60, 200],
            ObjectKind::Goal(goal::REFRIGERATOR) => [40, 180, 200],
            ObjectKind::Goal(goal::TABLE) => [160, 110, 40],
            ObjectKind::Goal(goal::TOILET) => [250, 250, 250],
            ObjectKind::Goal(goal::OVEN) => [90, 30, 30],
            ObjectKind::Goal(goal::TV) => [20, 20, 20],
            ObjectKind::Goal(_) => [60, 150, 60],
            ObjectKind::Counter => [180, 170, 150],
            ObjectKind::TvStand => [100, 80, 60],
            ObjectKind::Plant => [40, 120, 40],
            ObjectKind::Shelf => [130, 100, 70],
            ObjectKind::Crate => [170, 150, 110],
        }
    }

    /// Goal classes that belong in a room type.
    pub fn belongs_in(room: RoomType) -> &'static [u32] {
        match room {
            RoomType::Kitchen => &[goal::OVEN, goal::REFRIGERATOR, goal::MICROWAVE],
            RoomType::Bathroom => &[goal::TOILET],
            RoomType::Bedroom => &[goal::BED],
            RoomType::LivingRoom => &[goal::SOFA, goal::TV],
            RoomType::DiningRoom => &[goal::TABLE, goal::CHAIR],
            RoomType::Hallway => &[],
            RoomType::Office => &[goal::TABLE, goal::CHAIR],
        }
    }
}

/// One object of a floor: an axis-aligned box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Object {
    /// What it is.
    pub kind: ObjectKind,
    /// Index of the room it stands in.
    pub room: usize,
    /// Lower corner (x, y, z), metres.
    pub min: [f32; 3],
    /// Upper corner.
    pub max: [f32; 3],
    /// Whether it stands in a room its class does not belong to.
    pub misplaced: bool,
}

impl Object {
    /// The footprint on the floor.
    pub fn footprint(&self) -> super::geometry::Rect {
        super::geometry::Rect::new(self.min[0], self.min[1], self.max[0], self.max[1])
    }
}
