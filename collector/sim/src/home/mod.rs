//! Generated homes: multi-room floor plans whose room types predict the objects they hold,
//! with doors, furniture and goal objects, a navigation grid and geodesic distance fields.

mod canvas;
mod canvas_font;
mod distance_field;
mod floor;
mod floor_furnish;
mod floor_map;
mod floor_nav;
mod floor_walls;
mod geometry;
mod home_gen;
mod home_png;
mod min_entry;
mod nav_grid;
mod object;
mod path_png;
mod room;
mod shortest_path;

pub use canvas::Canvas;
pub use distance_field::{DistanceField, SUCCESS_DISTANCE};
pub use floor::{Door, Floor, Home, Room, Split, WALL_HEIGHT, WALL_THICKNESS, Wall};
pub use floor_map::FloorMap;
pub use floor_nav::FloorNav;
pub use geometry::Rect;
pub use home_gen::{floor_from_plan, generate_home, test_seeds};
pub use home_png::{HomePngError, write_home_png};
pub use nav_grid::{GRID_RESOLUTION, NavGrid, ROBOT_RADIUS};
pub use object::{Object, ObjectKind, goal};
pub use path_png::{EpisodePath, write_path_png};
pub use room::{RoomLook, RoomType};
pub use shortest_path::{ShortestPath, line_of_sight};
