//! Generated homes: multi-room floor plans whose room types predict the objects they hold,
//! with doors, furniture and goal objects, a navigation grid and geodesic distance fields.

mod distance_field;
mod floor;
mod floor_nav;
mod geometry;
mod home_gen;
mod home_png;
mod nav_grid;
mod object;
mod room;

pub use distance_field::{DistanceField, SUCCESS_DISTANCE};
pub use floor::{Door, Floor, Home, Room, Split, WALL_HEIGHT, WALL_THICKNESS, Wall};
pub use floor_nav::FloorNav;
pub use geometry::Rect;
pub use home_gen::{floor_from_plan, generate_home, test_seeds};
pub(crate) use home_png::write_floor_png;
pub use home_png::{HomePngError, write_home_png};
pub use nav_grid::{GRID_RESOLUTION, NavGrid, ROBOT_RADIUS};
pub use object::{Object, ObjectKind, goal};
pub use room::{RoomLook, RoomType};
