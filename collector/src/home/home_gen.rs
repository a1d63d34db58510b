//! The seeded home generator.

use sacnav_shared::{HomeConfig, SplitMix64};

use super::floor::{Door, Floor, Home, Room, Split, WALL_THICKNESS, Wall};
use super::geometry::Rect;
use super::nav_grid::NavGrid;
use super::object::{Object, ObjectKind, goal};
use super::room::RoomType;

/// Shortest side of a room, metres.
const MIN_SIDE: f32 = 2.4;
/// Free margin kept around doors (along the wall, beyond the opening).
const DOOR_MARGIN: f32 = 0.25;
/// Depth of the free area in front of a door.
const DOOR_CLEARANCE: f32 = 0.9;
/// Gap between furniture and walls or other furniture.
const GAP: f32 = 0.06;
/// Attempts to lay out a floor before giving up on a seed's draw.
const FLOOR_ATTEMPTS: usize = 64;

fn uniform(rng: &mut SplitMix64, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * rng.unit_f32()
}

/// Generates home `seed`: deterministic for a seed and a config.
pub fn generate_home(seed: u64, config: &HomeConfig) -> Home {
    let mut rng = SplitMix64::new(seed ^ 0x005A_C4A7_0000);
    let floors = if rng.unit_f32() < config.second_floor_chance {
        2
    } else {
        1
    };
    let floors = (0..floors)
        .map(|i| generate_floor(&mut rng, config, i))
        .collect();
    Home {
        seed,
        split: Split::of(seed),
        floors,
    }
}

/// The fixed test homes: consecutive seeds from [`Split::VALIDATION_END`] until they hold
/// [`Split::TEST_FLOORS`] floors.
pub fn test_seeds(config: &HomeConfig) -> Vec<u64> {
    let mut seeds = Vec::new();
    let mut floors = 0;
    let mut seed = Split::VALIDATION_END;
    while floors < Split::TEST_FLOORS {
        floors += generate_home(seed, config).floors.len();
        seeds.push(seed);
        seed += 1;
    }
    seeds
}

fn generate_floor(rng: &mut SplitMix64, config: &HomeConfig, index: u32) -> Floor {
    let mut last = None;
    for _ in 0..FLOOR_ATTEMPTS {
        match try_floor(rng, config, index) {
            Ok(floor) => return floor,
            Err(floor) => last = Some(floor),
        }
    }
    // Every attempt left something unreachable; the last one, with its offending objects
    // removed, is still a valid floor.
    last.unwrap_or_else(|| Floor {
        index,
        footprint: Rect::new(0.0, 0.0, 8.0, 8.0),
        rooms: Vec::new(),
        doors: Vec::new(),
        walls: Vec::new(),
        objects: Vec::new(),
    })
}

/// One attempt; `Err` carries a floor that is valid but misses the home's guarantees.
fn try_floor(rng: &mut SplitMix64, config: &HomeConfig, index: u32) -> Result<Floor, Floor> {
    let area = uniform(rng, config.area_min, config.area_max);
    let target = (area / uniform(rng, 11.0, 17.0)).round() as u32;
    let target = target.clamp(config.rooms_min, config.rooms_max) as usize;
    let aspect = uniform(rng, 1.0, 1.7);
    let w = (area * aspect).sqrt();
    let h = area / w;
    let footprint = Rect::new(0.0, 0.0, w, h);
    let rects = split_rooms(rng, footprint, target);
    let kinds = assign_types(rng, &rects, config);
    let rooms: Vec<Room> = rects
        .iter()
        .zip(&kinds)
        .map(|(r, &kind)| Room {
            kind,
            rect: *r,
            look: kind.look(),
        })
        .collect();
    let Some(doors) = place_doors(rng, &rooms, config) else {
        return Err(empty_floor(index, footprint, rooms));
    };
    let walls = build_walls(&rooms, &doors);
    let mut floor = Floor {
        index,
        footprint,
        rooms,
        doors,
        walls,
        objects: Vec::new(),
    };
    furnish(rng, &mut floor, config);
    if rects.len() < config.rooms_min as usize {
        return Err(floor);
    }
    // Furniture may cut a room off or hide a goal: drop the offending pieces, largest first.
    for _ in 0..floor.objects.len() + 1 {
        let grid = NavGrid::build(&floor);
        match grid.first_unreachable(&floor) {
            None => return Ok(floor),
            Some(room) => {
                let Some(victim) = floor
                    .objects
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| o.room == room)
                    .max_by(|a, b| a.1.footprint().area().total_cmp(&b.1.footprint().area()))
                    .map(|(i, _)| i)
                else {
                    return Err(floor);
                };
                floor.objects.remove(victim);
            }
        }
    }
    Err(floor)
}

/// A floor from a hand-made plan: rooms (which should tile a rectangle), doors and objects;
/// walls are built along every room edge with the door openings cut out.
pub fn floor_from_plan(
    index: u32,
    rooms: &[(RoomType, Rect)],
    doors: Vec<Door>,
    objects: Vec<Object>,
) -> Floor {
    let rooms: Vec<Room> = rooms
        .iter()
        .map(|&(kind, rect)| Room {
            kind,
            rect,
            look: kind.look(),
        })
        .collect();
    let mut footprint = rooms
        .first()
        .map_or(Rect::new(0.0, 0.0, 0.0, 0.0), |r| r.rect);
    for r in &rooms {
        footprint = Rect::new(
            footprint.min[0].min(r.rect.min[0]),
            footprint.min[1].min(r.rect.min[1]),
            footprint.max[0].max(r.rect.max[0]),
            footprint.max[1].max(r.rect.max[1]),
        );
    }
    let walls = build_walls(&rooms, &doors);
    Floor {
        index,
        footprint,
        rooms,
        doors,
        walls,
        objects,
    }
}

fn empty_floor(index: u32, footprint: Rect, rooms: Vec<Room>) -> Floor {
    Floor {
        index,
        footprint,
        rooms,
        doors: Vec::new(),
        walls: Vec::new(),
        objects: Vec::new(),
    }
}

/// Splits the footprint into `target` rooms by repeatedly cutting the largest room across its
/// longer side.
fn split_rooms(rng: &mut SplitMix64, footprint: Rect, target: usize) -> Vec<Rect> {
    let mut rects = vec![footprint];
    while rects.len() < target {
        let Some(i) = (0..rects.len())
            .filter(|&i| rects[i].width().max(rects[i].height()) >= 2.0 * MIN_SIDE)
            .max_by(|&a, &b| rects[a].area().total_cmp(&rects[b].area()))
        else {
            break;
        };
        let r = rects.swap_remove(i);
        let along_x = r.width() >= r.height();
        let len = if along_x { r.width() } else { r.height() };
        let lo = (0.35 * len).max(MIN_SIDE);
        let hi = (0.65 * len).min(len - MIN_SIDE);
        let cut = uniform(rng, lo, hi.max(lo));
        let (a, b) = if along_x {
            let x = r.min[0] + cut;
            (
                Rect::new(r.min[0], r.min[1], x, r.max[1]),
                Rect::new(x, r.min[1], r.max[0], r.max[1]),
            )
        } else {
            let y = r.min[1] + cut;
            (
                Rect::new(r.min[0], r.min[1], r.max[0], y),
                Rect::new(r.min[0], y, r.max[0], r.max[1]),
            )
        };
        rects.push(a);
        rects.push(b);
    }
    // A stable order (by position) keeps room indices meaningful across runs.
    rects.sort_by(|a, b| {
        (a.min[1], a.min[0])
            .partial_cmp(&(b.min[1], b.min[0]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    rects
}

/// Living room the largest, then a kitchen, a bedroom and a bathroom (the smallest), the rest
/// from the configured extra types (thin rooms become hallways when allowed).
fn assign_types(rng: &mut SplitMix64, rects: &[Rect], config: &HomeConfig) -> Vec<RoomType> {
    let mut order: Vec<usize> = (0..rects.len()).collect();
    order.sort_by(|&a, &b| rects[b].area().total_cmp(&rects[a].area()));
    let mut kinds = vec![RoomType::Bedroom; rects.len()];
    let mut free: Vec<usize> = order.clone();
    fn take(free: &mut Vec<usize>, pos: usize, kinds: &mut [RoomType], kind: RoomType) {
        if pos < free.len() {
            let i = free.remove(pos);
            kinds[i] = kind;
        }
    }
    take(&mut free, 0, &mut kinds, RoomType::LivingRoom);
    let k = rng.below(free.len().clamp(1, 3) as u64) as usize;
    take(&mut free, k, &mut kinds, RoomType::Kitchen);
    let last = free.len().saturating_sub(1);
    take(&mut free, last, &mut kinds, RoomType::Bathroom);
    let b = rng.below(free.len().max(1) as u64) as usize;
    take(&mut free, b, &mut kinds, RoomType::Bedroom);
    let extra: Vec<RoomType> = config
        .extra_room_types
        .iter()
        .map(|&i| RoomType::ALL[i])
        .collect();
    for i in free {
        let r = rects[i];
        let thin = r.width().min(r.height()) < 2.8
            && r.width().max(r.height()) > 2.2 * r.width().min(r.height());
        kinds[i] = if thin && extra.contains(&RoomType::Hallway) {
            RoomType::Hallway
        } else {
            let choices: Vec<RoomType> = extra
                .iter()
                .copied()
                .filter(|&t| t != RoomType::Hallway)
                .collect();
            if choices.is_empty() {
                extra[0]
            } else {
                choices[rng.below(choices.len() as u64) as usize]
            }
        };
    }
    kinds
}

/// A wall segment two rooms share: (room a, room b, wall runs along x, line coordinate, lo, hi).
struct Shared {
    rooms: [usize; 2],
    along_x: bool,
    line: f32,
    lo: f32,
    hi: f32,
}

fn shared_walls(rooms: &[Room]) -> Vec<Shared> {
    const EPS: f32 = 1e-3;
    let mut out = Vec::new();
    for i in 0..rooms.len() {
        for j in i + 1..rooms.len() {
            let (a, b) = (rooms[i].rect, rooms[j].rect);
            for (along_x, line) in [
                (
                    false,
                    if (a.max[0] - b.min[0]).abs() < EPS {
                        Some(a.max[0])
                    } else if (b.max[0] - a.min[0]).abs() < EPS {
                        Some(a.min[0])
                    } else {
                        None
                    },
                ),
                (
                    true,
                    if (a.max[1] - b.min[1]).abs() < EPS {
                        Some(a.max[1])
                    } else if (b.max[1] - a.min[1]).abs() < EPS {
                        Some(a.min[1])
                    } else {
                        None
                    },
                ),
            ] {
                let Some(line) = line else { continue };
                let k = usize::from(!along_x);
                let lo = a.min[k].max(b.min[k]);
                let hi = a.max[k].min(b.max[k]);
                if hi - lo > 0.0 {
                    out.push(Shared {
                        rooms: [i, j],
                        along_x,
                        line,
                        lo,
                        hi,
                    });
                }
            }
        }
    }
    out
}

/// Doors along a random spanning tree of the rooms (ordinary widths), plus some extra ones
/// (narrow with `narrow_door_chance`). `None` if the rooms cannot all be joined.
fn place_doors(rng: &mut SplitMix64, rooms: &[Room], config: &HomeConfig) -> Option<Vec<Door>> {
    let candidates: Vec<Shared> = shared_walls(rooms)
        .into_iter()
        .filter(|s| s.hi - s.lo >= config.door_max + 2.0 * DOOR_MARGIN)
        .collect();
    let mut order: Vec<(u64, usize)> = (0..candidates.len()).map(|i| (rng.next_u64(), i)).collect();
    order.sort_unstable();
    let mut parent: Vec<usize> = (0..rooms.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut doors = Vec::new();
    let mut extra = Vec::new();
    for (_, c) in order {
        let s = &candidates[c];
        let (ra, rb) = (root(&mut parent, s.rooms[0]), root(&mut parent, s.rooms[1]));
        if ra != rb {
            parent[ra] = rb;
            let width = uniform(rng, config.door_min, config.door_max);
            doors.push(door_on(rng, s, width, false));
        } else {
            extra.push(c);
        }
    }
    let components = (0..rooms.len())
        .filter(|&i| root(&mut parent, i) == i)
        .count();
    if components != 1 {
        return None;
    }
    for c in extra {
        if rng.unit_f32() < 0.25 {
            let narrow = rng.unit_f32() < config.narrow_door_chance;
            let width = if narrow {
                config.narrow_door
            } else {
                uniform(rng, config.door_min, config.door_max)
            };
            doors.push(door_on(rng, &candidates[c], width, narrow));
        }
    }
    Some(doors)
}

fn door_on(rng: &mut SplitMix64, s: &Shared, width: f32, narrow: bool) -> Door {
    let lo = s.lo + DOOR_MARGIN + width / 2.0;
    let hi = s.hi - DOOR_MARGIN - width / 2.0;
    let t = uniform(rng, lo, hi.max(lo));
    let center = if s.along_x { [t, s.line] } else { [s.line, t] };
    Door {
        rooms: s.rooms,
        center,
        width,
        along_x: s.along_x,
        narrow,
    }
}

/// Wall segments: every room edge, merged per line, door openings cut out.
fn build_walls(rooms: &[Room], doors: &[Door]) -> Vec<Wall> {
    use std::collections::BTreeMap;
    // (along_x, line in mm) -> intervals along the line
    let mut lines: BTreeMap<(bool, i64), Vec<(f32, f32)>> = BTreeMap::new();
    for r in rooms {
        let e = r.rect;
        for (along_x, line, lo, hi) in [
            (true, e.min[1], e.min[0], e.max[0]),
            (true, e.max[1], e.min[0], e.max[0]),
            (false, e.min[0], e.min[1], e.max[1]),
            (false, e.max[0], e.min[1], e.max[1]),
        ] {
            lines
                .entry((along_x, (line * 1000.0).round() as i64))
                .or_default()
                .push((lo, hi));
        }
    }
    let t = WALL_THICKNESS / 2.0;
    let mut walls = Vec::new();
    for ((along_x, line_mm), mut spans) in lines {
        let line = line_mm as f32 / 1000.0;
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f32, f32)> = Vec::new();
        for (lo, hi) in spans {
            match merged.last_mut() {
                Some(last) if lo <= last.1 + 1e-3 => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        for (lo, hi) in merged {
            // Cut the openings of the doors on this line; span ends get half a thickness more
            // so corners close, cut ends stay flush with the opening.
            let mut cuts: Vec<(f32, f32)> = doors
                .iter()
                .filter(|d| {
                    d.along_x == along_x
                        && ((if along_x { d.center[1] } else { d.center[0] }) - line).abs() < 1e-3
                })
                .map(|d| {
                    let c = if along_x { d.center[0] } else { d.center[1] };
                    (c - d.width / 2.0, c + d.width / 2.0)
                })
                .filter(|(a, b)| *b > lo && *a < hi)
                .collect();
            cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut start = lo - t;
            for (a, b) in cuts {
                if a > start {
                    walls.push(segment(along_x, line, start, a, t));
                }
                start = b;
            }
            if hi + t > start {
                walls.push(segment(along_x, line, start, hi + t, t));
            }
        }
    }
    walls
}

fn segment(along_x: bool, line: f32, a: f32, b: f32, t: f32) -> Wall {
    let rect = if along_x {
        Rect::new(a, line - t, b, line + t)
    } else {
        Rect::new(line - t, a, line + t, b)
    };
    Wall { rect }
}

/// Places each room's objects by its type (with occasional misplaced goal objects) plus clutter.
fn furnish(rng: &mut SplitMix64, floor: &mut Floor, config: &HomeConfig) {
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
