//! The `[home]` table: how generated homes look.

use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;

/// Room types of generated homes, with their config names.
pub const ROOM_TYPE_NAMES: [&str; 7] = [
    "kitchen",
    "bathroom",
    "bedroom",
    "living_room",
    "dining_room",
    "hallway",
    "office",
];

/// The `[home]` table. Sizes in metres, areas in square metres; [`HomeConfig::check`] holds
/// each field's range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HomeConfig {
    /// Fewest rooms per floor (default 4).
    pub rooms_min: u32,
    /// Most rooms per floor (default 12).
    pub rooms_max: u32,
    /// Smallest floor area (default 50).
    pub area_min: f32,
    /// Largest floor area (default 200).
    pub area_max: f32,
    /// Narrowest ordinary door (default 0.8).
    pub door_min: f32,
    /// Widest door (default 1.0).
    pub door_max: f32,
    /// Width of narrow doors, near the 0.36 m robot's limit (default 0.42).
    pub narrow_door: f32,
    /// Chance that an extra door (one not needed to connect the rooms) is narrow (default 0.3).
    pub narrow_door_chance: f32,
    /// Chance that a home has a second floor (default 0.15).
    pub second_floor_chance: f32,
    /// Chance that a goal object is placed in a room its class does not belong to (default 0.1).
    pub misplaced_chance: f32,
    /// Room types the generator may use beyond the mandatory ones (kitchen, bathroom,
    /// bedroom, living room); names from [`ROOM_TYPE_NAMES`].
    pub extra_room_types: Vec<String>,
}

impl Default for HomeConfig {
    fn default() -> Self {
        Self {
            rooms_min: 4,
            rooms_max: 12,
            area_min: 50.0,
            area_max: 200.0,
            door_min: 0.8,
            door_max: 1.0,
            narrow_door: 0.42,
            narrow_door_chance: 0.3,
            second_floor_chance: 0.15,
            misplaced_chance: 0.1,
            extra_room_types: ["bedroom", "bathroom", "dining_room", "hallway", "office"]
                .map(String::from)
                .to_vec(),
        }
    }
}

fn bad(field: &'static str, value: impl ToString, reason: impl Into<String>) -> ConfigError {
    ConfigError::Field {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl HomeConfig {
    /// Checks every field; the error names the first that is out of range.
    pub fn check(&self) -> Result<(), ConfigError> {
        let r = self;
        if r.rooms_min < 2 || r.rooms_min > r.rooms_max || r.rooms_max > 24 {
            return Err(bad(
                "home.rooms_min",
                r.rooms_min,
                format!("need 2 <= rooms_min <= rooms_max ({}) <= 24", r.rooms_max),
            ));
        }
        let finite_pos = |field, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, v, "must be a positive number"))
            }
        };
        for (field, v) in [
            ("home.area_min", r.area_min),
            ("home.area_max", r.area_max),
            ("home.door_min", r.door_min),
            ("home.door_max", r.door_max),
            ("home.narrow_door", r.narrow_door),
        ] {
            finite_pos(field, v)?;
        }
        if r.area_min > r.area_max {
            return Err(bad(
                "home.area_min",
                r.area_min,
                format!("must not exceed home.area_max ({})", r.area_max),
            ));
        }
        // Each room needs at least ~2.5 × 2.5 m.
        if r.area_max < 6.25 * r.rooms_min as f32 {
            return Err(bad(
                "home.area_max",
                r.area_max,
                format!(
                    "too small for home.rooms_min = {} rooms of at least 6.25 m²",
                    r.rooms_min
                ),
            ));
        }
        if r.door_min > r.door_max || r.door_max > 2.0 {
            return Err(bad(
                "home.door_min",
                r.door_min,
                format!("need door_min <= door_max ({}) <= 2.0", r.door_max),
            ));
        }
        if r.narrow_door > r.door_min {
            return Err(bad(
                "home.narrow_door",
                r.narrow_door,
                "must not exceed home.door_min",
            ));
        }
        for (field, v) in [
            ("home.narrow_door_chance", r.narrow_door_chance),
            ("home.second_floor_chance", r.second_floor_chance),
            ("home.misplaced_chance", r.misplaced_chance),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(field, v, "must be a probability within 0..=1"));
            }
        }
        for name in &r.extra_room_types {
            if !ROOM_TYPE_NAMES.contains(&name.as_str()) {
                return Err(bad(
                    "home.extra_room_types",
                    format!("{name:?}"),
                    format!("unknown room type; known: {}", ROOM_TYPE_NAMES.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// Indices into [`ROOM_TYPE_NAMES`] of the extra room types (bedrooms when none is named).
    pub fn extra_room_type_indices(&self) -> Vec<usize> {
        let extra: Vec<usize> = self
            .extra_room_types
            .iter()
            .filter_map(|name| ROOM_TYPE_NAMES.iter().position(|n| n == name))
            .collect();
        if extra.is_empty() { vec![2] } else { extra }
    }
}
