//! The seeded home generator.

use sacnav_shared::{HomeConfig, SplitMix64};

use super::floor::{Door, Floor, Home, Room, Split};
use super::floor_furnish::furnish;
use super::floor_walls::{build_walls, place_doors};
use super::geometry::Rect;
use super::nav_grid::NavGrid;
use super::object::Object;
use super::room::RoomType;

/// Shortest side of a room, metres.
const MIN_SIDE: f32 = 2.4;
/// Free margin kept around doors (along the wall, beyond the opening).
pub(super) const DOOR_MARGIN: f32 = 0.25;
/// Depth of the free area in front of a door.
pub(super) const DOOR_CLEARANCE: f32 = 0.9;
/// Gap between furniture and walls or other furniture.
pub(super) const GAP: f32 = 0.06;
/// Attempts to lay out a floor before giving up on a seed's draw.
const FLOOR_ATTEMPTS: usize = 64;

pub(super) fn uniform(rng: &mut SplitMix64, lo: f32, hi: f32) -> f32 {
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
        .extra_room_type_indices()
        .into_iter()
        .map(|i| RoomType::ALL[i])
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
