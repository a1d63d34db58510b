//! Generated homes: determinism, invariants over many seeds, splits, and geodesic distance on
//! hand-made layouts.

use sacnav_shared::Config;
use sacnav_sim::home::{
    DistanceField, Door, FloorNav, NavGrid, Object, ObjectKind, Rect, RoomType, Split,
    floor_from_plan, generate_home, goal, test_seeds,
};

fn config() -> sacnav_shared::HomeConfig {
    Config::load(None).expect("defaults").home
}

#[test]
fn the_same_seed_gives_the_same_home_bit_for_bit() {
    let cfg = config();
    for seed in [0, 1, 42, 999_999, 1_050_000] {
        let a = generate_home(seed, &cfg);
        let b = generate_home(seed, &cfg);
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        let bits = |h: &sacnav_sim::home::Home| -> Vec<u32> {
            h.floors
                .iter()
                .flat_map(|f| {
                    f.objects
                        .iter()
                        .flat_map(|o| o.min.iter().chain(&o.max).map(|v| v.to_bits()))
                })
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
    }
    assert_ne!(
        serde_json::to_string(&generate_home(1, &cfg)).unwrap(),
        serde_json::to_string(&generate_home(2, &cfg)).unwrap()
    );
}

#[test]
fn generated_homes_keep_their_invariants() {
    let cfg = config();
    let (mut goals, mut belonging, mut multi, mut narrow) = (0, 0, 0, 0);
    for seed in 0..150u64 {
        let home = generate_home(seed, &cfg);
        assert_eq!(home.split, Split::Train);
        multi += usize::from(home.floors.len() > 1);
        for floor in &home.floors {
            let ctx = format!("seed {seed} floor {}", floor.index);
            let n = floor.rooms.len() as u32;
            assert!(
                (cfg.rooms_min..=cfg.rooms_max).contains(&n),
                "{ctx}: {n} rooms"
            );
            let area = floor.footprint.area();
            assert!(
                area >= cfg.area_min - 0.01 && area <= cfg.area_max + 0.01,
                "{ctx}: area {area}"
            );
            let covered: f32 = floor.rooms.iter().map(|r| r.rect.area()).sum();
            assert!(
                (covered - area).abs() < 0.01,
                "{ctx}: rooms do not tile the floor"
            );
            for kind in [
                RoomType::Kitchen,
                RoomType::Bathroom,
                RoomType::Bedroom,
                RoomType::LivingRoom,
            ] {
                assert!(
                    floor.rooms.iter().any(|r| r.kind == kind),
                    "{ctx}: no {kind:?}"
                );
            }
            for d in &floor.doors {
                if d.narrow {
                    narrow += 1;
                    assert_eq!(d.width, cfg.narrow_door);
                } else {
                    assert!(
                        (cfg.door_min..=cfg.door_max).contains(&d.width),
                        "{ctx}: door {}",
                        d.width
                    );
                }
            }
            let grid = NavGrid::build(floor);
            assert_eq!(
                grid.first_unreachable(floor),
                None,
                "{ctx}: a room or goal is unreachable"
            );
            for d in floor.doors.iter().filter(|d| !d.narrow) {
                assert!(
                    grid.is_navigable(d.center),
                    "{ctx}: door at {:?} ({} m) not passable",
                    d.center,
                    d.width
                );
            }
            for o in &floor.objects {
                let fp = o.footprint();
                assert!(
                    floor.rooms[o.room].rect.encloses(&fp),
                    "{ctx}: {:?} outside its room",
                    o.kind
                );
                for w in &floor.walls {
                    assert!(
                        !w.rect.overlaps(&fp, 0.0),
                        "{ctx}: {:?} intersects a wall",
                        o.kind
                    );
                }
                for other in &floor.objects {
                    let stacked =
                        o.min[2] >= other.max[2] - 1e-4 || other.min[2] >= o.max[2] - 1e-4;
                    if !std::ptr::eq(o, other) && !stacked {
                        assert!(
                            !other.footprint().overlaps(&fp, 0.0),
                            "{ctx}: {:?} overlaps {:?}",
                            o.kind,
                            other.kind
                        );
                    }
                }
                if let Some(class) = o.kind.goal_class() {
                    goals += 1;
                    let home_room =
                        ObjectKind::belongs_in(floor.rooms[o.room].kind).contains(&class);
                    belonging += usize::from(home_room);
                    assert_eq!(
                        o.misplaced, !home_room,
                        "{ctx}: misplaced flag of {:?}",
                        o.kind
                    );
                }
            }
            // Every goal class present is reachable: its field is finite somewhere.
            let nav = FloorNav::new(floor);
            for class in floor.goal_classes() {
                let field = nav.field(floor, class);
                assert!(
                    field.distance.iter().any(|d| d.is_finite() && *d > 0.0),
                    "{ctx}: class {class} unreachable"
                );
            }
        }
    }
    let share = belonging as f64 / goals as f64;
    assert!(
        share > 0.85 && share < 1.0,
        "{belonging} of {goals} goal objects in their own room type"
    );
    assert!(
        multi > 5 && multi < 50,
        "{multi} of 150 homes have two floors"
    );
    assert!(narrow > 10, "only {narrow} narrow doors");
}

#[test]
fn the_test_split_is_fixed_and_disjoint_from_training() {
    let cfg = config();
    let seeds = test_seeds(&cfg);
    let floors: usize = seeds
        .iter()
        .map(|&s| generate_home(s, &cfg).floors.len())
        .sum();
    assert!(
        (Split::TEST_FLOORS..=Split::TEST_FLOORS + 1).contains(&floors),
        "{floors} test floors"
    );
    assert!(
        seeds
            .iter()
            .all(|&s| Split::of(s) == Split::Test && s >= Split::VALIDATION_END)
    );
    assert_eq!(seeds, test_seeds(&cfg));
    assert_eq!(Split::of(Split::TRAIN_END - 1), Split::Train);
    assert_eq!(Split::of(Split::TRAIN_END), Split::Validation);
}

fn tv_at(room: usize, x0: f32, y0: f32, x1: f32, y1: f32) -> Object {
    Object {
        kind: ObjectKind::Goal(goal::TV),
        room,
        min: [x0, y0, 0.0],
        max: [x1, y1, 0.6],
        misplaced: false,
    }
}

#[test]
fn geodesic_distance_along_a_corridor_is_the_straight_distance() {
    let floor = floor_from_plan(
        0,
        &[(RoomType::Hallway, Rect::new(0.0, 0.0, 10.0, 1.2))],
        vec![],
        vec![tv_at(0, 9.5, 0.3, 9.9, 0.9)],
    );
    let grid = NavGrid::build(&floor);
    let field = DistanceField::compute(&grid, &floor, goal::TV);
    for x in [1.0f32, 2.0, 4.5, 7.0] {
        // The success region starts 1 m before the object.
        let expected = 8.5 - x;
        let d = field.at([x, 0.6]).expect("reachable");
        assert!((d - expected).abs() < 0.08, "at x = {x}: {d} vs {expected}");
    }
    assert_eq!(field.at([9.2, 0.6]), Some(0.0));
    assert_eq!(
        field.at([0.05, 0.6]),
        None,
        "a cell touching the wall is not navigable"
    );
}

#[test]
fn geodesic_distance_goes_through_the_only_door() {
    // Two 5 × 5 rooms; the door is near the top of the wall between them.
    let door = Door {
        rooms: [0, 1],
        center: [5.0, 4.2],
        width: 0.9,
        along_x: false,
        narrow: false,
    };
    let floor = floor_from_plan(
        0,
        &[
            (RoomType::Bedroom, Rect::new(0.0, 0.0, 5.0, 5.0)),
            (RoomType::LivingRoom, Rect::new(5.0, 0.0, 10.0, 5.0)),
        ],
        vec![door],
        vec![tv_at(1, 6.0, 0.2, 7.0, 0.4)],
    );
    let grid = NavGrid::build(&floor);
    let field = DistanceField::compute(&grid, &floor, goal::TV);
    let start = [4.0f32, 0.8];
    let d = field.at(start).expect("reachable through the door");
    // Shortest path: up to the door, then down to the success region around the TV.
    let dist = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let tv = Rect::new(6.0, 0.2, 7.0, 0.4);
    let via_door = dist(start, [5.0, 4.2]) + (tv.distance_to([5.0, 4.2]) - 1.0);
    assert!(
        d >= via_door - 0.15 && d <= via_door * 1.09 + 0.15,
        "{d} vs {via_door}"
    );
    assert!(
        d > dist(start, [6.0, 0.4]) + 1.0,
        "the path went through the wall"
    );
    // Without the door the goal cannot be reached.
    let closed = floor_from_plan(
        0,
        &[
            (RoomType::Bedroom, Rect::new(0.0, 0.0, 5.0, 5.0)),
            (RoomType::LivingRoom, Rect::new(5.0, 0.0, 10.0, 5.0)),
        ],
        vec![],
        vec![tv_at(1, 6.0, 0.2, 7.0, 0.4)],
    );
    let closed_grid = NavGrid::build(&closed);
    assert_eq!(
        DistanceField::compute(&closed_grid, &closed, goal::TV).at(start),
        None
    );
}

#[test]
fn the_home_command_draws_a_png_with_every_room_colour() {
    let dir = tempfile::tempdir().unwrap();
    let png_path = dir.path().join("home.png");
    let out = super::run::sim_command()
        .args(["home", "--seed", "3", "--png"])
        .arg(&png_path)
        .output()
        .unwrap();
    super::run::assert_success(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["seed"], 3);
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(info.width > 200 && info.height > 200);
    let pixels: std::collections::HashSet<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let home = generate_home(3, &config());
    for room in &home.floors[0].rooms {
        assert!(
            pixels.contains(&room.look.floor_rgb),
            "no pixel of the {:?} floor colour",
            room.kind
        );
    }
    let bad = super::run::sim_command()
        .args(["home", "--seed", "3", "--png"])
        .arg(dir.path().join("missing-dir").join("x.png"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("missing-dir"));
}

#[test]
fn a_room_type_named_in_the_config_is_the_type_of_that_name() {
    let mut seen = Vec::new();
    for name in sacnav_shared::ROOM_TYPE_NAMES {
        let config = Config::from_toml(
            &format!("[home]\nextra_room_types = [\"{name}\"]\n"),
            "test",
        )
        .unwrap();
        let [index] = config.home.extra_room_type_indices()[..] else {
            panic!("{name}: {:?}", config.home.extra_room_types);
        };
        // The generator turns the config's index into a type through `RoomType::ALL`.
        let kind = RoomType::ALL[index];
        assert_eq!(kind.name(), name);
        assert_eq!(
            kind as usize, index,
            "RoomType::ALL is out of order at {name}"
        );
        assert!(
            !seen.contains(&kind),
            "{name} appears twice in RoomType::ALL"
        );
        seen.push(kind);
    }
    assert_eq!(seen.len(), RoomType::ALL.len());
}
