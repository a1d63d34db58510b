//! Furnishing a generated floor: goal objects in the rooms their class belongs to (now and
//! then a misplaced one), furniture against walls and in room centres.

use sacnav_shared::{HomeConfig, SplitMix64};

use super::floor::{Floor, WALL_THICKNESS};
use super::geometry::Rect;
use super::home_gen::{DOOR_CLEARANCE, GAP, uniform};
use super::object::{Object, ObjectKind, goal};
use super::room::RoomType;

/// Places each room's objects by its type (with occasional misplaced goal objects) plus clutter.
pub(super) fn furnish(rng: &mut SplitMix64, floor: &mut Floor, config: &HomeConfig) {
    for room in 0..floor.rooms.len() {
        let kind = floor.rooms[room].kind;
        let mut wanted: Vec<u32> = ObjectKind::belongs_in(kind).to_vec();
        if kind == RoomType::DiningRoom {
            // A table in the middle and chairs around it.
            let table = ObjectKind::Goal(goal::TABLE);
            if let Some(table) = place_centered(rng, floor, room, table, false) {
                let chairs = 2 + rng.below(3) as usize;
                place_chairs(rng, floor, room, &table, chairs);
            } else {
                place_against_wall(rng, floor, room, table, 0.0, false);
                place_goal(rng, floor, room, goal::CHAIR, false);
            }
            wanted.clear();
        }
        for class in wanted {
            place_goal(rng, floor, room, class, false);
        }
        if rng.unit_f32() < config.misplaced_chance {
            let class = rng.below(9) as u32;
            if !ObjectKind::belongs_in(kind).contains(&class) {
                place_goal(rng, floor, room, class, true);
            }
        }
        for _ in 0..rng.below(3) {
            let clutter = ObjectKind::CLUTTER[rng.below(3) as usize];
            place_against_wall(rng, floor, room, clutter, 0.0, false);
        }
    }
}

fn place_goal(rng: &mut SplitMix64, floor: &mut Floor, room: usize, class: u32, misplaced: bool) {
    let kind = ObjectKind::Goal(class);
    match class {
        goal::MICROWAVE => {
            if let Some(counter) =
                place_against_wall(rng, floor, room, ObjectKind::Counter, 0.0, false)
            {
                put_on(floor, &counter, kind, misplaced);
            }
        }
        goal::TV => {
            if let Some(stand) =
                place_against_wall(rng, floor, room, ObjectKind::TvStand, 0.0, false)
            {
                put_on(floor, &stand, kind, misplaced);
            }
        }
        goal::TABLE if rng.unit_f32() < 0.5 => {
            place_centered(rng, floor, room, kind, misplaced);
        }
        _ => {
            place_against_wall(rng, floor, room, kind, 0.0, misplaced);
        }
    }
}

/// Puts `kind` on top of `base`, centred, set back against the same wall.
fn put_on(floor: &mut Floor, base: &Object, kind: ObjectKind, misplaced: bool) {
    let [w, d, h] = kind.size();
    let c = [
        (base.min[0] + base.max[0]) / 2.0,
        (base.min[1] + base.max[1]) / 2.0,
    ];
    let base_w = base.max[0] - base.min[0];
    let base_d = base.max[1] - base.min[1];
    // Keep the base's orientation: the longer side of the base runs along its wall.
    let (sx, sy) = if (base_w >= base_d) == (w >= d) {
        (w, d)
    } else {
        (d, w)
    };
    let (sx, sy) = (sx.min(base_w), sy.min(base_d));
    floor.objects.push(Object {
        kind,
        room: base.room,
        min: [c[0] - sx / 2.0, c[1] - sy / 2.0, base.max[2]],
        max: [c[0] + sx / 2.0, c[1] + sy / 2.0, base.max[2] + h],
        misplaced,
    });
}

fn fits(floor: &Floor, room: usize, fp: &Rect) -> bool {
    let inner = floor.rooms[room]
        .rect
        .grown(-(WALL_THICKNESS / 2.0 + GAP / 2.0));
    inner.encloses(fp)
        && !floor
            .objects
            .iter()
            .any(|o| o.footprint().overlaps(fp, GAP))
        && !floor
            .doors
            .iter()
            .any(|d| d.clearance(DOOR_CLEARANCE).overlaps(fp, 0.0))
}

fn place_against_wall(
    rng: &mut SplitMix64,
    floor: &mut Floor,
    room: usize,
    kind: ObjectKind,
    z0: f32,
    misplaced: bool,
) -> Option<Object> {
    let [w, d, h] = kind.size();
    let inner = floor.rooms[room].rect.grown(-(WALL_THICKNESS / 2.0 + GAP));
    for _ in 0..40 {
        let side = rng.below(4);
        let (sx, sy) = if side < 2 { (w, d) } else { (d, w) };
        if sx > inner.width() || sy > inner.height() {
            continue;
        }
        let x = uniform(rng, inner.min[0], inner.max[0] - sx);
        let y = uniform(rng, inner.min[1], inner.max[1] - sy);
        let (x, y) = match side {
            0 => (x, inner.min[1]),
            1 => (x, inner.max[1] - sy),
            2 => (inner.min[0], y),
            _ => (inner.max[0] - sx, y),
        };
        let fp = Rect::new(x, y, x + sx, y + sy);
        if fits(floor, room, &fp) {
            let o = Object {
                kind,
                room,
                min: [fp.min[0], fp.min[1], z0],
                max: [fp.max[0], fp.max[1], z0 + h],
                misplaced,
            };
            floor.objects.push(o.clone());
            return Some(o);
        }
    }
    None
}

fn place_centered(
    rng: &mut SplitMix64,
    floor: &mut Floor,
    room: usize,
    kind: ObjectKind,
    misplaced: bool,
) -> Option<Object> {
    let [w, d, h] = kind.size();
    let r = floor.rooms[room].rect;
    for _ in 0..20 {
        let (sx, sy) = if rng.below(2) == 0 { (w, d) } else { (d, w) };
        let c = r.center();
        let jitter = [uniform(rng, -0.4, 0.4), uniform(rng, -0.4, 0.4)];
        let x = c[0] + jitter[0] - sx / 2.0;
        let y = c[1] + jitter[1] - sy / 2.0;
        let fp = Rect::new(x, y, x + sx, y + sy);
        // Leave a passage of at least 0.8 m around a free-standing piece.
        if fits(floor, room, &fp.grown(0.8)) {
            let o = Object {
                kind,
                room,
                min: [fp.min[0], fp.min[1], 0.0],
                max: [fp.max[0], fp.max[1], h],
                misplaced,
            };
            floor.objects.push(o.clone());
            return Some(o);
        }
    }
    None
}

fn place_chairs(rng: &mut SplitMix64, floor: &mut Floor, room: usize, table: &Object, n: usize) {
    let [w, d, h] = ObjectKind::Goal(goal::CHAIR).size();
    let t = table.footprint();
    let c = t.center();
    let g = GAP + 0.02;
    let spots = [
        [c[0] - w / 2.0, t.max[1] + g],
        [c[0] - w / 2.0, t.min[1] - g - d],
        [t.min[0] - g - w, c[1] - d / 2.0],
        [t.max[0] + g, c[1] - d / 2.0],
    ];
    let start = rng.below(4) as usize;
    for k in 0..n.min(4) {
        let [x, y] = spots[(start + k) % 4];
        let fp = Rect::new(x, y, x + w, y + d);
        if fits(floor, room, &fp) {
            floor.objects.push(Object {
                kind: ObjectKind::Goal(goal::CHAIR),
                room,
                min: [fp.min[0], fp.min[1], 0.0],
                max: [fp.max[0], fp.max[1], h],
                misplaced: false,
            });
        }
    }
}
