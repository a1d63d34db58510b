//! The any-angle shortest path SPL divides by, on grids whose true shortest length is known:
//! a straight corridor, an open room at an angle the 8-connected field gets worst, an L-turn
//! and a doorway; and its line-of-sight test at cell corners.

use sacnav_sim::home::{DistanceField, NavGrid, ShortestPath, line_of_sight};

const RES: f32 = 0.05;

/// A grid of `w × h` cells of `RES` metres, origin (0, 0), navigable where `open(x, y)`.
fn grid(w: usize, h: usize, open: impl Fn(usize, usize) -> bool) -> NavGrid {
    let navigable: Vec<bool> = (0..w * h).map(|i| open(i % w, i / w)).collect();
    NavGrid {
        origin: [0.0, 0.0],
        resolution: RES,
        width: w,
        height: h,
        free: navigable.clone(),
        navigable,
    }
}

/// The centre of cell (x, y), metres.
fn centre(x: usize, y: usize) -> [f32; 2] {
    [(x as f32 + 0.5) * RES, (y as f32 + 0.5) * RES]
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The any-angle length and the field's (8-connected) length from cell `start` to the single
/// goal cell `goal`.
fn lengths(g: &NavGrid, start: (usize, usize), goal: (usize, usize)) -> (f32, f32) {
    let field = DistanceField::from_sources(g, 0, &[goal.1 * g.width + goal.0]);
    let path = ShortestPath::search(g, &field, centre(start.0, start.1)).unwrap();
    assert_eq!(path.waypoints.first(), Some(&centre(start.0, start.1)));
    assert_eq!(path.waypoints.last(), Some(&centre(goal.0, goal.1)));
    let along: f32 = path.waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
    assert!((along - path.length).abs() < 1e-4);
    (path.length, field.at(centre(start.0, start.1)).unwrap())
}

fn assert_within_1_percent(what: &str, got: f32, exact: f32) {
    let err = (got - exact).abs() / exact;
    assert!(
        err < 0.01,
        "{what}: {got} m against {exact} m ({:.2} %)",
        100.0 * err
    );
}

#[test]
fn a_straight_corridor_is_its_length() {
    let g = grid(140, 20, |_, _| true);
    let (any, _) = lengths(&g, (3, 10), (130, 10));
    assert_within_1_percent("corridor", any, dist(centre(3, 10), centre(130, 10)));
}

#[test]
fn an_open_room_at_22_degrees_is_straight_where_the_grid_is_8_percent_long() {
    // tan 22.5° ≈ 0.414: the worst angle for 8-connected steps.
    let g = grid(130, 60, |_, _| true);
    let (any, grid_len) = lengths(&g, (2, 2), (122, 52));
    let exact = dist(centre(2, 2), centre(122, 52));
    assert_within_1_percent("open room", any, exact);
    assert!(
        grid_len > 1.07 * exact,
        "the field's {grid_len} m should be about 8 % over {exact} m"
    );
}

#[test]
fn an_l_turn_bends_at_its_inner_corner() {
    // Corridors 1 m wide: x in [0, 6] m along the bottom, then up x in [5, 6] m to y = 6 m.
    let g = grid(120, 120, |x, y| y < 20 || x >= 100);
    let (start, goal) = ((2, 10), (110, 116));
    let (any, grid_len) = lengths(&g, start, goal);
    // The shortest path touches the inner corner of the free region, the point (5, 1) m.
    let corner = [5.0, 1.0];
    let exact = dist(centre(start.0, start.1), corner) + dist(corner, centre(goal.0, goal.1));
    assert_within_1_percent("L-turn", any, exact);
    assert!(
        any < grid_len,
        "{any} m is not shorter than the field's {grid_len} m"
    );
}

#[test]
fn a_doorway_is_passed_at_its_jamb() {
    // Two rooms 4 m deep side by side, a wall 0.2 m thick at x in [4, 4.2] m with a door of
    // 0.8 m at y in [3.2, 4] m.
    let g = grid(164, 80, |x, y| {
        !(80..84).contains(&x) || (64..80).contains(&y)
    });
    let (start, goal) = ((10, 5), (150, 8));
    let (any, _) = lengths(&g, start, goal);
    // Down from the door's lower jamb on both sides of the wall: (4, 3.2) and (4.2, 3.2) m.
    let (a, b) = ([4.0, 3.2], [4.2, 3.2]);
    let exact = dist(centre(start.0, start.1), a) + dist(a, b) + dist(b, centre(goal.0, goal.1));
    assert_within_1_percent("doorway", any, exact);
}

#[test]
fn no_path_squeezes_between_diagonal_cells_or_starts_off_the_grid() {
    // Two blocked cells touching at a corner, on the line between two free cells.
    let g = grid(4, 4, |x, y| !((x, y) == (1, 2) || (x, y) == (2, 1)));
    assert!(
        !line_of_sight(&g, 0, 3 * 4 + 3),
        "through the corner of (1,2) and (2,1)"
    );
    assert!(line_of_sight(&g, 0, 3), "along the free bottom row");
    let open = grid(4, 4, |_, _| true);
    assert!(line_of_sight(&open, 0, 15));
    // A start on a blocked cell, or off the grid, has no path.
    let field = DistanceField::from_sources(&g, 0, &[0]);
    assert!(ShortestPath::search(&g, &field, centre(1, 2)).is_none());
    assert!(ShortestPath::search(&g, &field, [-1.0, 0.5]).is_none());
    // A start inside the region is there already.
    assert_eq!(
        ShortestPath::search(&g, &field, centre(0, 0))
            .unwrap()
            .length,
        0.0
    );
}
