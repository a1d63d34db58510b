//! Walls and doors of a generated floor: the walls rooms share, doors placed on them so every
//! room is reachable, and the wall segments left around the doors.

use sacnav_shared::{HomeConfig, SplitMix64};

use super::floor::{Door, Room, WALL_THICKNESS, Wall};
use super::geometry::Rect;
use super::home_gen::{DOOR_MARGIN, uniform};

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
pub(super) fn place_doors(
    rng: &mut SplitMix64,
    rooms: &[Room],
    config: &HomeConfig,
) -> Option<Vec<Door>> {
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
pub(super) fn build_walls(rooms: &[Room], doors: &[Door]) -> Vec<Wall> {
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
