//! The triangles of a floor: walls, objects, floors and ceilings, with baked shading.

use bytemuck::{Pod, Zeroable};

use crate::home::{Floor, WALL_HEIGHT};

/// One vertex: position (m), colour (linear 0..1, shading baked in), class id (goal class + 1,
/// 0 for everything that is not a goal object).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// World position.
    pub position: [f32; 3],
    /// Colour.
    pub color: [f32; 3],
    /// Goal class + 1, or 0.
    pub class_id: u32,
}

/// Light direction (towards the light), normalised: from above, slightly from the south-west.
const LIGHT: [f32; 3] = [0.30, 0.45, 0.84];

fn shade(rgb: [u8; 3], normal: [f32; 3]) -> [f32; 3] {
    let lambert = (normal[0] * LIGHT[0] + normal[1] * LIGHT[1] + normal[2] * LIGHT[2]).max(0.0);
    let k = 0.45 + 0.55 * lambert;
    rgb.map(|c| (f32::from(c) / 255.0 * k).min(1.0))
}

fn quad(
    out: &mut Vec<Vertex>,
    corners: [[f32; 3]; 4],
    normal: [f32; 3],
    rgb: [u8; 3],
    class_id: u32,
) {
    let color = shade(rgb, normal);
    for i in [0, 1, 2, 0, 2, 3] {
        out.push(Vertex {
            position: corners[i],
            color,
            class_id,
        });
    }
}

/// The six faces of an axis-aligned box.
fn cuboid(out: &mut Vec<Vertex>, min: [f32; 3], max: [f32; 3], rgb: [u8; 3], class_id: u32) {
    let [x0, y0, z0] = min;
    let [x1, y1, z1] = max;
    quad(
        out,
        [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
        [0.0, 0.0, 1.0],
        rgb,
        class_id,
    );
    quad(
        out,
        [[x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]],
        [0.0, 0.0, -1.0],
        rgb,
        class_id,
    );
    quad(
        out,
        [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],
        [0.0, -1.0, 0.0],
        rgb,
        class_id,
    );
    quad(
        out,
        [[x1, y1, z0], [x0, y1, z0], [x0, y1, z1], [x1, y1, z1]],
        [0.0, 1.0, 0.0],
        rgb,
        class_id,
    );
    quad(
        out,
        [[x0, y1, z0], [x0, y0, z0], [x0, y0, z1], [x0, y1, z1]],
        [-1.0, 0.0, 0.0],
        rgb,
        class_id,
    );
    quad(
        out,
        [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
        [1.0, 0.0, 0.0],
        rgb,
        class_id,
    );
}

/// Triangles (a list, no index buffer) of `floor`: each room's floor and ceiling in its look,
/// walls in the look of the room they face most, every object in its class colour.
pub fn floor_triangles(floor: &Floor) -> Vec<Vertex> {
    let mut v = Vec::new();
    for room in &floor.rooms {
        let r = room.rect;
        let (x0, y0, x1, y1) = (r.min[0], r.min[1], r.max[0], r.max[1]);
        quad(
            &mut v,
            [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]],
            [0.0, 0.0, 1.0],
            room.look.floor_rgb,
            0,
        );
        quad(
            &mut v,
            [
                [x0, y0, WALL_HEIGHT],
                [x0, y1, WALL_HEIGHT],
                [x1, y1, WALL_HEIGHT],
                [x1, y0, WALL_HEIGHT],
            ],
            [0.0, 0.0, 1.0],
            [235, 235, 235],
            0,
        );
    }
    for wall in &floor.walls {
        let c = wall.rect.center();
        let rgb = floor
            .room_at(c)
            .or_else(|| floor.room_at([c[0] + 0.1, c[1] + 0.1]))
            .map_or([220, 220, 220], |i| floor.rooms[i].look.wall_rgb);
        cuboid(
            &mut v,
            [wall.rect.min[0], wall.rect.min[1], 0.0],
            [wall.rect.max[0], wall.rect.max[1], WALL_HEIGHT],
            rgb,
            0,
        );
    }
    for o in &floor.objects {
        let class_id = o.kind.goal_class().map_or(0, |c| c + 1);
        cuboid(&mut v, o.min, o.max, o.kind.rgb(), class_id);
    }
    v
}
