//! The physical world of one floor: walls and objects as fixed rapier colliders, the robot's
//! base moved through it by shape casts (stuck) or rapier's character controller (slide).

use rapier3d::control::{CharacterLength, KinematicCharacterController};
use rapier3d::parry::query::ShapeCastOptions;
use rapier3d::prelude::*;
use sacnav_shared::{CollisionMode, LIDAR_RAYS, SimConfig};

use crate::home::{Floor, ROBOT_RADIUS, WALL_HEIGHT};

/// Height of the robot's base cylinder, metres.
pub const BASE_HEIGHT: f32 = 0.3;
/// Height of the LiDAR above the floor, metres.
pub const LIDAR_HEIGHT: f32 = 0.2;
/// Field of view of the LiDAR, radians (220°).
pub const LIDAR_FOV: f32 = 220.0 * std::f32::consts::PI / 180.0;
/// Height of the camera above the floor, metres.
pub const CAMERA_HEIGHT: f32 = 0.88;
/// Horizontal (and vertical) field of view of the camera, radians (79°).
pub const CAMERA_FOV: f32 = 79.0 * std::f32::consts::PI / 180.0;
/// Sub-steps per control period: motion is integrated as short straight moves.
const SUBSTEPS: u32 = 5;
/// Gap kept between the base and an obstacle after a stop, metres.
const SKIN: f32 = 0.002;

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f32,
    /// y, metres.
    pub y: f32,
    /// Heading, radians in (−π, π].
    pub yaw: f32,
}

/// What one control period of motion did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveOutcome {
    /// The pose afterwards.
    pub pose: Pose2,
    /// Whether an obstacle blocked (part of) the commanded motion.
    pub collided: bool,
    /// Distance travelled, metres.
    pub travelled: f32,
}

/// The static geometry of a floor, ready for robot motion and LiDAR queries.
pub struct World {
    physics: PhysicsWorld,
    /// Collider of each object of the floor, by object index.
    object_colliders: Vec<ColliderHandle>,
    base: SharedShape,
    controller: KinematicCharacterController,
    config: SimConfig,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("colliders", &self.physics.colliders.len())
            .finish()
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut a = a % tau;
    if a <= -std::f32::consts::PI {
        a += tau;
    } else if a > std::f32::consts::PI {
        a -= tau;
    }
    a
}

impl World {
    /// Builds the world of `floor`: every wall and every object as a fixed box.
    pub fn new(floor: &Floor, config: &SimConfig) -> Self {
        let mut physics = PhysicsWorld::new();
        let mut add_box = |min: [f32; 3], max: [f32; 3]| {
            let half = Vector::new(
                (max[0] - min[0]) / 2.0,
                (max[1] - min[1]) / 2.0,
                (max[2] - min[2]) / 2.0,
            );
            let center = Vector::new(
                (max[0] + min[0]) / 2.0,
                (max[1] + min[1]) / 2.0,
                (max[2] + min[2]) / 2.0,
            );
            physics.insert_collider(
                ColliderBuilder::cuboid(half.x, half.y, half.z).translation(center),
                None,
            )
        };
        for w in &floor.walls {
            add_box(
                [w.rect.min[0], w.rect.min[1], 0.0],
                [w.rect.max[0], w.rect.max[1], WALL_HEIGHT],
            );
        }
        let object_colliders = floor
            .objects
            .iter()
            .map(|o| add_box(o.min, o.max))
            .collect();
        physics.detect_collisions(&(), &());
        let controller = KinematicCharacterController {
            up: Vector::Z,
            offset: CharacterLength::Absolute(SKIN),
            slide: true,
            snap_to_ground: None,
            ..KinematicCharacterController::default()
        };
        Self {
            physics,
            object_colliders,
            base: SharedShape::cylinder(BASE_HEIGHT / 2.0, ROBOT_RADIUS),
            controller,
            config: config.clone(),
        }
    }

    fn base_pose(&self, x: f32, y: f32) -> Pose {
        // rapier's cylinders stand along y: turn it upright along z.
        Pose::new(
            Vector::new(x, y, BASE_HEIGHT / 2.0 + 0.01),
            Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0),
        )
    }

    /// Whether the base, centred at (x, y), overlaps an obstacle.
    pub fn collides_at(&self, x: f32, y: f32) -> bool {
        let q = self.physics.query_pipeline();
        q.intersect_shape(self.base_pose(x, y), self.base.as_ref())
            .next()
            .is_some()
    }

    /// Clips a twist to the robot's limits: (linear m/s, angular rad/s).
    pub fn clip_action(&self, action: [f32; 2]) -> [f32; 2] {
        let c = &self.config;
        let v = if action[0].is_finite() {
            action[0].clamp(-c.max_reverse, c.max_linear)
        } else {
            0.0
        };
        let w = if action[1].is_finite() {
            action[1].clamp(-c.max_angular, c.max_angular)
        } else {
            0.0
        };
        [v, w]
    }

    /// Applies twist `action` (clipped) for one control period from `pose`.
    pub fn step(&self, pose: Pose2, action: [f32; 2]) -> MoveOutcome {
        let [v, w] = self.clip_action(action);
        let dt = self.config.control_period_s / SUBSTEPS as f32;
        let q = self.physics.query_pipeline();
        let (mut x, mut y, mut yaw) = (pose.x, pose.y, pose.yaw);
        let mut collided = false;
        let mut travelled = 0.0;
        for _ in 0..SUBSTEPS {
            // Turning in place never collides (the base is round); translate along the
            // heading at the middle of the sub-step.
            let mid = yaw + 0.5 * w * dt;
            yaw = wrap_angle(yaw + w * dt);
            let want = Vector::new(mid.cos() * v * dt, mid.sin() * v * dt, 0.0);
            if want.length() < 1e-7 {
                continue;
            }
            let from = self.base_pose(x, y);
            let moved = match self.config.collision {
                CollisionMode::Stuck => {
                    // A hit is reported where the gap shrinks to the skin, so the base never
                    // ends closer to an obstacle than that; motion away from a close obstacle
                    // is not a hit.
                    let cast = |target: f32| {
                        let options = ShapeCastOptions {
                            max_time_of_impact: 1.0,
                            target_distance: target,
                            stop_at_penetration: false,
                            compute_impact_geometry_on_penetration: true,
                        };
                        q.cast_shape(&from, want, self.base.as_ref(), options)
                    };
                    let mut hit = cast(SKIN);
                    if let Some((_, h)) = &hit {
                        // Already at the skin and not moving closer (along a wall): that is
                        // no collision; cast again with half the skin to catch what lies ahead.
                        if h.time_of_impact <= 1e-6 && want.dot(h.normal1) >= -1e-7 {
                            hit = cast(SKIN / 2.0);
                        }
                    }
                    match hit {
                        Some((_, h)) => {
                            collided = true;
                            want * h.time_of_impact
                        }
                        None => want,
                    }
                }
                CollisionMode::Slide => {
                    let m =
                        self.controller
                            .move_shape(dt, &q, self.base.as_ref(), &from, want, |_| {});
                    let mut t = m.translation;
                    t.z = 0.0;
                    if t.length() < want.length() - 1e-4 {
                        collided = true;
                    }
                    t
                }
            };
            x += moved.x;
            y += moved.y;
            travelled += moved.length();
            if collided && self.config.collision == CollisionMode::Stuck {
                // Stuck: the rest of this period's linear motion is lost, turning goes on.
                return MoveOutcome {
                    pose: Pose2 {
                        x,
                        y,
                        yaw: wrap_angle(pose.yaw + w * self.config.control_period_s),
                    },
                    collided,
                    travelled,
                };
            }
        }
        MoveOutcome {
            pose: Pose2 { x, y, yaw },
            collided,
            travelled,
        }
    }

    /// A LiDAR scan from `pose`: [`LIDAR_RAYS`] rays evenly over [`LIDAR_FOV`], centred on the
    /// heading and ordered right to left, each the agent-relative hit point (x forward, y left,
    /// z up, metres, origin on the floor under the robot's centre). A ray that hits nothing
    /// within `sim.lidar_range` reports the point at that range.
    pub fn lidar(&self, pose: Pose2, out: &mut [[f32; 3]]) {
        debug_assert_eq!(out.len(), LIDAR_RAYS);
        let q = self.physics.query_pipeline();
        let range = self.config.lidar_range;
        let origin = Vector::new(pose.x, pose.y, LIDAR_HEIGHT);
        let step = LIDAR_FOV / (LIDAR_RAYS - 1) as f32;
        for (i, p) in out.iter_mut().enumerate() {
            let rel = -LIDAR_FOV / 2.0 + i as f32 * step;
            let a = pose.yaw + rel;
            let ray = Ray::new(origin, Vector::new(a.cos(), a.sin(), 0.0));
            let d = q.cast_ray(&ray, range, true).map_or(range, |(_, toi)| toi);
            *p = [rel.cos() * d, rel.sin() * d, LIDAR_HEIGHT];
        }
    }

    /// Whether object `index` of the floor is visible from a camera at `pose` (height
    /// [`CAMERA_HEIGHT`]) within `half_angle` of the optical axis horizontally and within the
    /// camera's vertical field of view: some point of its box (centre, face centres, corners
    /// pulled 10 % inwards) is in that window and the first thing a ray to it meets is the
    /// object itself.
    pub fn object_visible(
        &self,
        floor: &Floor,
        index: usize,
        pose: Pose2,
        half_angle: f32,
    ) -> bool {
        let Some(o) = floor.objects.get(index) else {
            return false;
        };
        let Some(&handle) = self.object_colliders.get(index) else {
            return false;
        };
        let q = self.physics.query_pipeline();
        let eye = Vector::new(pose.x, pose.y, CAMERA_HEIGHT);
        let (cos, sin) = (pose.yaw.cos(), pose.yaw.sin());
        let half_vertical = (CAMERA_FOV / 2.0).tan();
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        for tx in [0.1f32, 0.5, 0.9] {
            for ty in [0.1f32, 0.5, 0.9] {
                for tz in [0.1f32, 0.5, 0.9] {
                    let p = Vector::new(
                        lerp(o.min[0], o.max[0], tx),
                        lerp(o.min[1], o.max[1], ty),
                        lerp(o.min[2], o.max[2], tz),
                    );
                    let d = p - eye;
                    let forward = d.x * cos + d.y * sin;
                    let left = -d.x * sin + d.y * cos;
                    if forward <= 0.05
                        || left.abs() > forward * half_angle.tan()
                        || d.z.abs() > forward * half_vertical
                    {
                        continue;
                    }
                    let len = d.length();
                    let ray = Ray::new(eye, d / len);
                    if let Some((hit, _)) = q.cast_ray(&ray, len + 0.01, true)
                        && hit == handle
                    {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Distance along the ray from `origin` in direction `dir` (world frame, unit length) to the
    /// first wall or object, if one is closer than `max`.
    pub fn ray_distance(&self, origin: [f32; 3], dir: [f32; 3], max: f32) -> Option<f32> {
        let q = self.physics.query_pipeline();
        let ray = Ray::new(
            Vector::new(origin[0], origin[1], origin[2]),
            Vector::new(dir[0], dir[1], dir[2]),
        );
        q.cast_ray(&ray, max, true).map(|(_, toi)| toi)
    }
}
