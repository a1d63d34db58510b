//! Robot physics and LiDAR against analytic expectations.

use sacnav_shared::{CollisionMode, Config, LIDAR_RAYS, SimConfig, SplitMix64};
use sacnav_sim::home::{Rect, RoomType, floor_from_plan};
use sacnav_sim::{Pose2, World};

fn sim(mode: CollisionMode) -> SimConfig {
    SimConfig {
        collision: mode,
        ..Config::load(None).unwrap().sim
    }
}

/// A single empty 6 × 6 m room: wall faces at 0.05 and 5.95 on both axes.
fn room_world(mode: CollisionMode) -> World {
    let floor = floor_from_plan(
        0,
        &[(RoomType::LivingRoom, Rect::new(0.0, 0.0, 6.0, 6.0))],
        vec![],
        vec![],
    );
    World::new(&floor, &sim(mode))
}

const FACE: f32 = 5.95;
const RADIUS: f32 = 0.18;

#[test]
fn free_motion_follows_the_unicycle_model() {
    let world = room_world(CollisionMode::Stuck);
    let start = Pose2 {
        x: 3.0,
        y: 3.0,
        yaw: 0.3,
    };
    let straight = world.step(start, [0.4, 0.0]);
    assert!(!straight.collided);
    assert!((straight.pose.x - (3.0 + 0.1 * 0.3f32.cos())).abs() < 1e-5);
    assert!((straight.pose.y - (3.0 + 0.1 * 0.3f32.sin())).abs() < 1e-5);
    let turn = world.step(start, [0.0, 1.0]);
    assert_eq!((turn.pose.x, turn.pose.y), (3.0, 3.0));
    assert!((turn.pose.yaw - 0.55).abs() < 1e-6);
    // An arc: compare with the closed form x = x0 + v/w (sin(θ + wT) − sin θ), …
    let (v, w, t) = (0.5f32, 1.2f32, 0.25f32);
    let arc = world.step(start, [v, w]);
    let ex = 3.0 + v / w * ((0.3 + w * t).sin() - 0.3f32.sin());
    let ey = 3.0 - v / w * ((0.3 + w * t).cos() - 0.3f32.cos());
    assert!(
        (arc.pose.x - ex).abs() < 1e-3 && (arc.pose.y - ey).abs() < 1e-3,
        "{:?} vs ({ex}, {ey})",
        arc.pose
    );
    // Actions beyond the limits are clipped.
    let fast = world.step(start, [9.0, 0.0]);
    assert!((fast.travelled - 0.5 * 0.25).abs() < 1e-5);
    assert_eq!(world.clip_action([f32::NAN, -99.0]), [0.0, -1.5]);
}

fn drive_into_top_wall(mode: CollisionMode, steps: usize) -> (Pose2, usize) {
    let world = room_world(mode);
    // Heading 45° up and to the right, 0.8 m below the top wall's face.
    let mut pose = Pose2 {
        x: 2.0,
        y: FACE - RADIUS - 0.8,
        yaw: std::f32::consts::FRAC_PI_4,
    };
    let mut collisions = 0;
    for _ in 0..steps {
        let out = world.step(pose, [0.5, 0.0]);
        collisions += usize::from(out.collided);
        pose = out.pose;
    }
    (pose, collisions)
}

#[test]
fn stuck_stops_at_contact_and_slide_slides_along_the_wall() {
    // 20 steps of 0.125 m = 2.5 m of commanded motion; contact after 0.8 / sin 45° = 1.13 m.
    let (stuck, hits) = drive_into_top_wall(CollisionMode::Stuck, 20);
    assert!((stuck.y - (FACE - RADIUS)).abs() < 0.01, "{stuck:?}");
    assert!(
        (stuck.x - 2.8).abs() < 0.01,
        "stuck robot moved along the wall: {stuck:?}"
    );
    assert!(hits >= 10, "collision flag set {hits} times");
    let (slide, hits) = drive_into_top_wall(CollisionMode::Slide, 20);
    assert!((slide.y - (FACE - RADIUS)).abs() < 0.02, "{slide:?}");
    // After contact the tangential part of the motion goes on: (2.5 − 1.131) × cos 45°.
    let expected_x = 2.8 + (2.5 - 0.8 * std::f32::consts::SQRT_2) * std::f32::consts::FRAC_1_SQRT_2;
    assert!(
        (slide.x - expected_x).abs() < 0.05,
        "{slide:?} vs x = {expected_x}"
    );
    assert!(hits >= 10);
}

#[test]
fn lidar_points_match_the_room_geometry() {
    let world = room_world(CollisionMode::Stuck);
    let mut scan = vec![[0.0f32; 3]; LIDAR_RAYS];
    world.lidar(
        Pose2 {
            x: 3.0,
            y: 3.0,
            yaw: 0.0,
        },
        &mut scan,
    );
    let d = FACE - 3.0;
    let step = 220.0f32.to_radians() / (LIDAR_RAYS - 1) as f32;
    for (i, p) in scan.iter().enumerate() {
        let a = -110.0f32.to_radians() + i as f32 * step;
        assert!((p[2] - 0.2).abs() < 1e-6);
        // Which wall the ray meets: front (x), left/right (y) or the back ones.
        let expected = if a.abs() <= std::f32::consts::FRAC_PI_4 {
            [d, d * a.tan()]
        } else {
            let s = a.sin().signum();
            [d * a.cos() / a.sin().abs(), s * d]
        };
        assert!(
            (p[0] - expected[0]).abs() < 2e-3 && (p[1] - expected[1]).abs() < 2e-3,
            "ray {i} at {a}: {p:?} vs {expected:?}"
        );
    }
    // Rotated, the scan is the same in the robot's frame.
    let mut turned = vec![[0.0f32; 3]; LIDAR_RAYS];
    world.lidar(
        Pose2 {
            x: 3.0,
            y: 3.0,
            yaw: std::f32::consts::FRAC_PI_2,
        },
        &mut turned,
    );
    for (a, b) in scan.iter().zip(&turned) {
        assert!((a[0] - b[0]).abs() < 2e-3 && (a[1] - b[1]).abs() < 2e-3);
    }
    // Out of range: the point at the range, along the ray.
    let short = World::new(
        &floor_from_plan(
            0,
            &[(RoomType::LivingRoom, Rect::new(0.0, 0.0, 6.0, 6.0))],
            vec![],
            vec![],
        ),
        &SimConfig {
            lidar_range: 1.0,
            ..sim(CollisionMode::Stuck)
        },
    );
    short.lidar(
        Pose2 {
            x: 3.0,
            y: 3.0,
            yaw: 0.0,
        },
        &mut scan,
    );
    for p in &scan {
        assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn the_same_actions_give_the_same_trajectory_bit_for_bit() {
    let run = |mode| {
        let world = room_world(mode);
        let mut rng = SplitMix64::new(77);
        let mut pose = Pose2 {
            x: 3.0,
            y: 3.0,
            yaw: 0.0,
        };
        let mut bits = Vec::new();
        for _ in 0..400 {
            let action = [rng.unit_f32() * 0.6 - 0.1, rng.unit_f32() * 3.0 - 1.5];
            pose = world.step(pose, action).pose;
            bits.extend([pose.x.to_bits(), pose.y.to_bits(), pose.yaw.to_bits()]);
            assert!(
                !world.collides_at(pose.x, pose.y),
                "{mode:?}: robot inside a wall at {pose:?}"
            );
        }
        bits
    };
    for mode in [CollisionMode::Stuck, CollisionMode::Slide] {
        assert_eq!(run(mode), run(mode));
    }
}

#[test]
fn random_driving_in_generated_homes_never_enters_an_obstacle() {
    use sacnav_sim::home::{NavGrid, generate_home};
    let config = Config::load(None).unwrap();
    for seed in 0..12u64 {
        let home = generate_home(seed, &config.home);
        let floor = &home.floors[0];
        let grid = NavGrid::build(floor);
        let start = (0..grid.navigable.len())
            .find(|&i| grid.navigable[i])
            .unwrap();
        let c = grid.center(start % grid.width, start / grid.width);
        for mode in [CollisionMode::Stuck, CollisionMode::Slide] {
            let world = World::new(floor, &sim(mode));
            assert!(
                !world.collides_at(c[0], c[1]),
                "seed {seed}: navigable cell in collision"
            );
            let mut rng = SplitMix64::new(seed);
            let mut pose = Pose2 {
                x: c[0],
                y: c[1],
                yaw: 0.0,
            };
            let mut collisions = 0;
            for _ in 0..300 {
                let out = world.step(
                    pose,
                    [rng.unit_f32() * 0.6 - 0.1, rng.unit_f32() * 3.0 - 1.5],
                );
                collisions += usize::from(out.collided);
                pose = out.pose;
                assert!(
                    !world.collides_at(pose.x, pose.y),
                    "seed {seed} {mode:?}: inside an obstacle at {pose:?}"
                );
                assert!(
                    floor.footprint.contains([pose.x, pose.y]),
                    "seed {seed} {mode:?}: left the floor"
                );
            }
            assert!(
                collisions > 0,
                "seed {seed} {mode:?}: 300 random steps never touched anything"
            );
        }
    }
}
