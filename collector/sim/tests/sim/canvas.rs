//! The canvas the maps and video frames are drawn on, and a floor map fitted to a panel.

use sacnav_shared::HomeConfig;
use sacnav_sim::home::{Canvas, FloorMap, generate_home};

#[test]
fn drawing_is_clipped_to_the_canvas() {
    let mut c = Canvas::new(4, 3, [255; 3]);
    c.fill(-5, -5, 10, 0, [1, 2, 3]);
    c.put(4, 0, [9; 3]);
    c.put(-1, 2, [9; 3]);
    assert_eq!(c.get(0, 0), Some([1, 2, 3]));
    assert_eq!(c.get(3, 0), Some([1, 2, 3]));
    assert_eq!(c.get(3, 1), Some([255; 3]));
    assert_eq!(c.get(4, 0), None);
    assert_eq!(c.rgb().len(), 4 * 3 * 3);
}

#[test]
fn text_is_as_wide_as_it_is_measured() {
    let mut c = Canvas::new(40, 10, [0; 3]);
    let w = Canvas::text_width("A1", 2);
    assert_eq!(w, 14);
    c.text_at(1, 1, "A1", 2, [255; 3]);
    let lit: Vec<usize> = (0..40)
        .filter(|&x| (0..10).any(|y| c.get(x, y) == Some([255; 3])))
        .collect();
    assert_eq!(lit.first(), Some(&1));
    assert_eq!(lit.last(), Some(&(w as usize)));
}

#[test]
fn a_pasted_picture_lands_where_it_is_put() {
    let mut small = Canvas::new(2, 2, [7; 3]);
    small.put(1, 1, [8; 3]);
    let mut c = Canvas::new(5, 5, [0; 3]);
    c.paste(&small, 3, 3);
    assert_eq!(c.get(3, 3), Some([7; 3]));
    assert_eq!(c.get(4, 4), Some([8; 3]));
    assert_eq!(c.get(2, 2), Some([0; 3]));
    c.line((0, 0), (4, 0), 1, [5; 3]);
    assert!((0..5).all(|x| c.get(x, 0) == Some([5; 3])));
}

#[test]
fn a_fitted_map_fits_and_puts_the_floor_inside() {
    let home = generate_home(3, &HomeConfig::default());
    let floor = &home.floors[0];
    let map = FloorMap::fitted(floor, 3, 200, 160);
    assert!(map.canvas().width() <= 200, "{}", map.canvas().width());
    assert!(map.canvas().height() <= 160, "{}", map.canvas().height());
    let px = map.to_px();
    let (x0, y0) = px(floor.footprint.min);
    let (x1, y1) = px(floor.footprint.max);
    for (x, y) in [(x0, y0), (x1 - 1, y1)] {
        assert!(x >= 0 && (x as usize) < map.canvas().width(), "{x}");
        assert!(y >= 0 && (y as usize) < map.canvas().height(), "{y}");
    }
    // North is up: the far corner is above and to the right of the near one.
    assert!(x1 > x0 && y1 < y0);
    // The walls are drawn: some pixel is black.
    assert!(map.canvas().rgb().chunks(3).any(|p| p == [0, 0, 0]));
}
