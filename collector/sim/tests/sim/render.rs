//! The camera renderer against physics ray casts and geometric visibility (runs on a GPU or
//! on Mesa's lavapipe; `.ci/run` installs it).

use sacnav_shared::{Config, FrameLayout, LayoutConfig};
use sacnav_sim::render::Renderer;
use sacnav_sim::{CAMERA_FOV, CAMERA_HEIGHT, Env, EpisodeMode, Pose2};

fn renderer(size: u32) -> Renderer {
    Renderer::new(size, size).unwrap_or_else(|e| panic!("{e}"))
}

fn body_for(layout: &FrameLayout) -> Vec<u64> {
    vec![0u64; layout.body_bytes() / 8]
}

#[test]
fn depth_at_pixel_centres_matches_ray_casts() {
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let mut r = renderer(64);
    let mut storage = body_for(&layout);
    let (mut checked, mut close) = (0, 0);
    for seed in 0..6 {
        env.reset(seed).unwrap();
        let (floor, world) = env.floor_and_world().unwrap();
        r.set_floor(floor);
        let pose = env.observation().unwrap().pose;
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
        r.render(pose, 0, &layout, body).unwrap();
        let depth = layout.body(body).depth().unwrap().to_vec();
        let t = (CAMERA_FOV / 2.0).tan();
        let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
        for py in (0..64).step_by(3) {
            for px in (0..64).step_by(3) {
                let nx = (px as f32 + 0.5) / 64.0 * 2.0 - 1.0;
                let ny = 1.0 - (py as f32 + 0.5) / 64.0 * 2.0;
                let (dx, dy) = (nx * t, ny * t);
                // Direction with unit forward component: right·dx + up·dy + forward.
                let d = [s * dx + c, -c * dx + s, dy];
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let dir = [d[0] / norm, d[1] / norm, d[2] / norm];
                let eye = [pose.x, pose.y, CAMERA_HEIGHT];
                let plane = if dir[2] < 0.0 {
                    -CAMERA_HEIGHT / dir[2]
                } else if dir[2] > 0.0 {
                    (2.5 - CAMERA_HEIGHT) / dir[2]
                } else {
                    f32::INFINITY
                };
                let hit = world
                    .ray_distance(eye, dir, 60.0)
                    .unwrap_or(f32::INFINITY)
                    .min(plane);
                let expected = hit / norm;
                let got = depth[py * 64 + px];
                checked += 1;
                if (got - expected).abs() <= 0.02 + 0.01 * expected {
                    close += 1;
                }
            }
        }
    }
    assert!(
        close as f64 >= 0.95 * checked as f64,
        "{close} of {checked} pixels within tolerance"
    );
}

#[test]
fn the_goal_mask_agrees_with_geometric_visibility_and_with_depth() {
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let mut r = renderer(64);
    let mut storage = body_for(&layout);
    let (mut agree, mut total, mut visible) = (0, 0, 0);
    for seed in 0..40 {
        let start = env.reset(seed).unwrap();
        let (floor, world) = env.floor_and_world().unwrap();
        r.set_floor(floor);
        for k in 0..8 {
            let pose = Pose2 {
                yaw: start.pose.yaw + k as f32 * std::f32::consts::FRAC_PI_4,
                ..start.pose
            };
            let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
            r.render(pose, start.goal_class, &layout, body).unwrap();
            let views = layout.body(body);
            let mask = views.mask().unwrap();
            let depth = views.depth().unwrap();
            assert!(
                mask.iter().zip(depth).all(|(&m, &d)| m == 0 || d > 0.0),
                "goal pixels without depth"
            );
            let empty = depth.iter().filter(|&&d| d <= 0.0).count();
            assert!(
                empty * 200 <= depth.len(),
                "{empty} pixels show nothing inside a closed home"
            );
            let rendered = mask.contains(&1);
            let geometric = floor
                .objects
                .iter()
                .enumerate()
                .filter(|(_, o)| o.kind.goal_class() == Some(start.goal_class))
                .any(|(i, _)| world.object_visible(floor, i, pose, CAMERA_FOV / 2.0));
            total += 1;
            agree += usize::from(rendered == geometric);
            visible += usize::from(geometric);
        }
    }
    assert!(visible > 20, "only {visible} poses saw the goal");
    assert!(
        agree as f64 >= 0.9 * total as f64,
        "mask and geometric visibility agree on {agree} of {total} poses"
    );
}

#[test]
fn resolutions_change_the_layout_and_render() {
    for size in [64u32, 128, 256] {
        let layout = FrameLayout::new(&LayoutConfig {
            width: size,
            height: size,
            ..Default::default()
        })
        .unwrap();
        let config = Config::load(None).unwrap();
        let mut env = Env::new(&config, EpisodeMode::Eval);
        let start = env.reset(1).unwrap();
        let mut r = renderer(size);
        r.set_floor(env.floor_and_world().unwrap().0);
        let mut storage = body_for(&layout);
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
        r.render(start.pose, start.goal_class, &layout, body)
            .unwrap();
        let rgb = layout.body(body).rgb().unwrap();
        assert_eq!(rgb.len(), (size * size * 3) as usize);
        assert!(rgb.iter().any(|&b| b > 0), "black image at {size}");
        // A layout of another size is refused, naming both.
        let other = FrameLayout::new(&LayoutConfig {
            width: size / 2,
            height: size / 2,
            ..Default::default()
        })
        .unwrap();
        let mut small = body_for(&other);
        let err = r
            .render(start.pose, 0, &other, bytemuck::cast_slice_mut(&mut small))
            .unwrap_err();
        assert!(err.to_string().contains(&format!("{size}x{size}")), "{err}");
    }
}

#[test]
fn success_by_rendered_mask_agrees_with_the_geometric_test() {
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let mut r = renderer(64);
    let mut storage = body_for(&layout);
    let half = (0.2 * (CAMERA_FOV / 2.0).tan()).atan();
    let (mut agree, mut total, mut seen) = (0, 0, 0);
    for seed in 0..30 {
        let start = env.reset(seed).unwrap();
        let goals = env.goal_centers();
        let (floor, world) = env.floor_and_world().unwrap();
        r.set_floor(floor);
        for g in goals {
            for k in 0..12 {
                let a = k as f32 * std::f32::consts::TAU / 12.0;
                for radius in [0.9f32, 1.3] {
                    let p = [g[0] + radius * a.cos(), g[1] + radius * a.sin()];
                    if !env.is_navigable(p) {
                        continue;
                    }
                    let facing = (g[1] - p[1]).atan2(g[0] - p[0]);
                    for off in [0.0f32, 0.12, -0.3] {
                        let pose = Pose2 {
                            x: p[0],
                            y: p[1],
                            yaw: facing + off,
                        };
                        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
                        r.render(pose, start.goal_class, &layout, body).unwrap();
                        let mask = layout.body(body).mask().unwrap();
                        let rendered = (0..64).any(|y| mask[y * 64 + 25..y * 64 + 39].contains(&1));
                        let geometric = floor
                            .objects
                            .iter()
                            .enumerate()
                            .filter(|(_, o)| o.kind.goal_class() == Some(start.goal_class))
                            .any(|(i, _)| world.object_visible(floor, i, pose, half));
                        total += 1;
                        seen += usize::from(geometric);
                        agree += usize::from(rendered == geometric);
                    }
                }
            }
        }
    }
    assert!(seen > 50, "only {seen} poses had the goal in the centre");
    assert!(
        agree as f64 >= 0.9 * total as f64,
        "rendered and geometric success agree on {agree} of {total} poses"
    );
}

#[test]
fn the_view_command_writes_images_of_a_few_poses_and_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = super::run::sim_command()
        .args([
            "view", "--seed", "4", "--poses", "3", "--every", "5", "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    super::run::assert_success(&out);
    for k in 0..3 {
        for kind in ["rgb", "depth", "mask"] {
            let p = dir.path().join(format!("view-{k:02}-{kind}.png"));
            let bytes = std::fs::read(&p).unwrap_or_else(|_| panic!("{} missing", p.display()));
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        }
    }
    assert!(dir.path().join("path.png").is_file());
}

/// The view of episode 3's start, rendered once and kept: later renders must match it closely.
const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/golden/episode3-start-rgb.png"
);

fn golden_view() -> Vec<u8> {
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let start = env.reset(3).unwrap();
    let mut r = renderer(64);
    r.set_floor(env.floor_and_world().unwrap().0);
    let mut storage = body_for(&layout);
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    r.render(start.pose, start.goal_class, &layout, body)
        .unwrap();
    layout.body(body).rgb().unwrap().to_vec()
}

#[test]
fn a_fixed_view_matches_its_golden_image() {
    let rgb = golden_view();
    if std::env::var_os("SACNAV_WRITE_GOLDEN").is_some() {
        sacnav_sim::render::write_rgb_png(GOLDEN.as_ref(), 64, 64, &rgb).unwrap();
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(GOLDEN).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut golden = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut golden).unwrap();
    assert_eq!((info.width, info.height), (64, 64));
    let diffs: Vec<u8> = rgb
        .iter()
        .zip(&golden)
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    let mean = diffs.iter().map(|&d| f64::from(d)).sum::<f64>() / diffs.len() as f64;
    let far = diffs.iter().filter(|&&d| d > 24).count();
    // A GPU may rasterise edges a little differently from lavapipe: tolerate a few pixels.
    assert!(
        mean < 2.0 && far * 100 <= diffs.len(),
        "mean difference {mean:.2}, {far} values off by more than 24"
    );
}

#[test]
fn a_batch_of_tiled_views_equals_the_views_rendered_one_by_one() {
    use sacnav_sim::render::View;
    let config = Config::load(None).unwrap();
    let layout = config.layout.clone();
    let mut env = Env::new(&config, EpisodeMode::Eval);
    let mut single = renderer(64);
    let mut batch = Renderer::tiled(64, 64, 9).unwrap();
    assert_eq!(batch.tiles(), 9);
    // Three environments (floor slots), three poses each.
    let mut views = Vec::new();
    let mut floors = Vec::new();
    for (slot, seed) in [2u64, 5, 9].into_iter().enumerate() {
        let start = env.reset(seed).unwrap();
        let floor = env.floor_and_world().unwrap().0.clone();
        batch.set_floor_slot(slot, &floor);
        for k in 0..3 {
            let pose = Pose2 {
                yaw: start.pose.yaw + k as f32 * 2.0,
                ..start.pose
            };
            views.push(View {
                pose,
                goal_class: start.goal_class,
                slot,
            });
        }
        floors.push(floor);
    }
    let mut storages: Vec<Vec<u64>> = (0..views.len()).map(|_| body_for(&layout)).collect();
    {
        let mut bodies: Vec<&mut [u8]> = storages
            .iter_mut()
            .map(|s| bytemuck::cast_slice_mut::<u64, u8>(s))
            .collect();
        batch.render_batch(&views, &layout, &mut bodies).unwrap();
    }
    for (v, stored) in views.iter().zip(&storages) {
        single.set_floor(&floors[v.slot]);
        let mut one = body_for(&layout);
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut one);
        single.render(v.pose, v.goal_class, &layout, body).unwrap();
        let tiled: &[u8] = bytemuck::cast_slice(stored);
        let (a, b) = (layout.body(body), layout.body(tiled));
        // Rasterising at another place of the target may move an edge pixel; depth values may
        // differ in their last bits.
        let rgb_off = a
            .rgb()
            .unwrap()
            .chunks(3)
            .zip(b.rgb().unwrap().chunks(3))
            .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > 2))
            .count();
        let mask_off = a
            .mask()
            .unwrap()
            .iter()
            .zip(b.mask().unwrap())
            .filter(|(x, y)| x != y)
            .count();
        let depth_off = a
            .depth()
            .unwrap()
            .iter()
            .zip(b.depth().unwrap())
            .filter(|(x, y)| (*x - *y).abs() > 1e-3 * x.abs().max(1.0))
            .count();
        assert!(
            rgb_off <= 40 && mask_off <= 40 && depth_off <= 40,
            "tile differs: {rgb_off} RGB, {mask_off} mask, {depth_off} depth pixels"
        );
    }
}

#[test]
fn without_a_vulkan_adapter_the_error_says_what_to_install() {
    let dir = tempfile::tempdir().unwrap();
    let out = super::run::sim_command()
        .args(["view", "--seed", "1", "--out"])
        .arg(dir.path())
        .env("VK_ICD_FILENAMES", dir.path().join("no-such-driver.json"))
        .env("VK_DRIVER_FILES", dir.path().join("no-such-driver.json"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
