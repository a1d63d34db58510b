//! Room types and their looks.

use serde::Serialize;

/// The type of a room: it predicts which objects the room holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomType {
    /// Oven, refrigerator, microwave.
    Kitchen,
    /// Toilet.
    Bathroom,
    /// Bed.
    Bedroom,
    /// Sofa, TV.
    LivingRoom,
    /// Table and chairs.
    DiningRoom,
    /// Corridor between rooms.
    Hallway,
    /// Desk (table) and chair.
    Office,
}

impl RoomType {
    /// Every type, in the order of `sacnav_shared::ROOM_TYPE_NAMES` (a test of the sim checks it).
    pub const ALL: [RoomType; 7] = [
        RoomType::Kitchen,
        RoomType::Bathroom,
        RoomType::Bedroom,
        RoomType::LivingRoom,
        RoomType::DiningRoom,
        RoomType::Hallway,
        RoomType::Office,
    ];

    /// Config name.
    pub fn name(self) -> &'static str {
        sacnav_shared::ROOM_TYPE_NAMES[self as usize]
    }

    /// The look of the type: floor and wall colours and a material id the renderer uses.
    /// Every type has its own, so semantics can be seen.
    pub fn look(self) -> RoomLook {
        let (floor, wall) = match self {
            RoomType::Kitchen => ([214, 208, 190], [236, 232, 200]),
            RoomType::Bathroom => ([170, 205, 220], [225, 240, 245]),
            RoomType::Bedroom => ([150, 110, 80], [210, 190, 220]),
            RoomType::LivingRoom => ([120, 90, 60], [235, 220, 180]),
            RoomType::DiningRoom => ([140, 70, 60], [240, 210, 200]),
            RoomType::Hallway => ([128, 128, 128], [215, 215, 210]),
            RoomType::Office => ([70, 90, 110], [200, 215, 200]),
        };
        RoomLook {
            floor_rgb: floor,
            wall_rgb: wall,
            material: self as u32,
        }
    }
}

/// How a room looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RoomLook {
    /// Floor colour.
    pub floor_rgb: [u8; 3],
    /// Wall colour.
    pub wall_rgb: [u8; 3],
    /// Material id.
    pub material: u32,
}
