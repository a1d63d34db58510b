// One pass, three outputs: shaded colour, depth along the optical axis (metres), goal mask.

struct Camera {
    view_proj: mat4x4<f32>,
    view: mat4x4<f32>,
    goal: u32,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec3<f32>,
    @location(2) class_id: u32,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
    @location(1) depth: f32,
    @location(2) @interpolate(flat) class_id: u32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let world = vec4<f32>(v.position, 1.0);
    out.clip = camera.view_proj * world;
    out.depth = -(camera.view * world).z;
    out.color = v.color;
    out.class_id = v.class_id;
    return out;
}

struct FragmentOut {
    @location(0) color: vec4<f32>,
    @location(1) depth: f32,
    @location(2) mask: u32,
};

@fragment
fn fs_main(v: VertexOut) -> FragmentOut {
    var out: FragmentOut;
    out.color = vec4<f32>(v.color, 1.0);
    out.depth = v.depth;
    out.mask = select(0u, 1u, v.class_id == camera.goal + 1u);
    return out;
}
