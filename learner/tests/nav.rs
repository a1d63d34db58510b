//! The navigation inputs and encoder on burn's CPU backend.

#![allow(clippy::unwrap_used)]

use burn::tensor::Tensor;
use sacnav_learner::{NavTraining, Sac, SacConfig, Transitions, select_device};
use sacnav_policy::{
    Encoder, EncoderInput, LaneFrames, NavEncoderConfig, NavInput, NavInputConfig, NavInputError,
    NavNetSpec, ResNetConfig,
};
use sacnav_shared::CropBatch;
use sacnav_shared::{Config, FrameFlags, NetPreset};

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap()
}

/// The bits of a tensor's values, if there is one.
fn bits<const D: usize>(t: Option<Tensor<D>>) -> Option<Vec<u32>> {
    t.map(|t| values(t).into_iter().map(f32::to_bits).collect())
}

/// A default-layout batch (64×64 RGB, depth, mask, LiDAR) with recognisable contents.
fn crops(b: usize, t: usize) -> (Config, CropBatch) {
    let config = Config::load(None).unwrap();
    let mut c = CropBatch::new(&config.layout, b, t);
    let px = 64 * 64;
    for i in 0..b * t {
        for p in 0..px {
            c.rgb[(i * px + p) * 3] = 255; // red everywhere
            c.depth[i * px + p] = if p < px / 2 { 20.0 } else { 2.5 };
            c.mask[i * px + p] = u8::from(p % 64 < 16);
        }
        for r in 0..222 * 3 {
            c.lidar[i * 666 + r] = 4.0;
        }
        c.headers[i].goal_class = (i % 9) as u32;
        c.headers[i].prev_action = [0.25, -0.75];
        c.headers[i].action = [0.5, 1.5];
        c.headers[i].reward = -0.1;
        c.valid[i] = 1;
    }
    c.headers[1].flags = FrameFlags::BUMPED;
    (config, c)
}

/// The `small` preset reads its images and LiDAR as the patches of its first convolutions:
/// the same pooled pixels and scaled points, unfolded.
#[test]
fn the_small_preset_reads_the_same_observations_unfolded() {
    let (config, mut c) = crops(2, 3);
    for (i, v) in c.lidar.iter_mut().enumerate() {
        *v = (i % 17) as f32 - 8.0;
    }
    let device = select_device("flex").unwrap();
    let small = NavEncoderConfig::small(NavInputConfig::default(), 64).input;
    let (ip, lp) = (small.image_patches.unwrap(), small.lidar_patches.unwrap());
    let pixels =
        NavInput::from_crops(&c, &config.layout, &NavInputConfig::default(), &device).unwrap();
    let unfolded = NavInput::from_crops(&c, &config.layout, &small, &device).unwrap();
    assert!(unfolded.images.is_none() && unfolded.lidar.is_none());
    let rows = unfolded.image_patches.clone().unwrap();
    assert_eq!(rows.dims(), [6 * 7 * 7, 5 * 3 * 3]);
    assert_eq!(
        values(rows),
        ip.unfold_2d(&values(pixels.images.clone().unwrap()), 6, 5, 16)
    );
    let rows = unfolded.lidar_patches.clone().unwrap();
    assert_eq!(rows.dims(), [6 * 73, 3 * 5]);
    assert_eq!(values(rows), lp.unfold_1d(&c.lidar, 6, 222, 3, 1.0 / 8.0));
    // Tap 0 of channel 0 at position 1 is point 3's x (stride 3), scaled by 1/8.
    assert_eq!(
        lp.unfold_1d(&c.lidar, 1, 222, 3, 1.0 / 8.0)[15],
        c.lidar[9] / 8.0
    );
    let bits = |t: Tensor<2>| values(t).into_iter().map(f32::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(pixels.goal.clone()), bits(unfolded.goal.clone()));
    assert_eq!(
        bits(pixels.prev_action.clone()),
        bits(unfolded.prev_action.clone())
    );
}

/// A collector's lanes act on their frames read where they were rendered: the same inputs,
/// bit for bit, as the same observations copied into a crop batch, in both presets' forms.
#[test]
fn lane_frames_read_in_place_give_the_inputs_of_the_same_crops() {
    let (config, mut c) = crops(5, 1);
    for (i, v) in c.lidar.iter_mut().enumerate() {
        *v = (i % 23) as f32 - 11.0;
    }
    for (i, v) in c.depth.iter_mut().enumerate() {
        *v = (i % 31) as f32 * 0.4;
    }
    let layout = &config.layout;
    let px = 64 * 64;
    let mut storage: Vec<Vec<u64>> = (0..5)
        .map(|_| vec![0u64; layout.body_bytes() / 8])
        .collect();
    for (i, words) in storage.iter_mut().enumerate() {
        let mut body = layout.body_mut(bytemuck::cast_slice_mut(words));
        body.rgb_mut()
            .unwrap()
            .copy_from_slice(&c.rgb[i * px * 3..(i + 1) * px * 3]);
        body.depth_mut()
            .unwrap()
            .copy_from_slice(&c.depth[i * px..(i + 1) * px]);
        body.mask_mut()
            .unwrap()
            .copy_from_slice(&c.mask[i * px..(i + 1) * px]);
        let lidar: &mut [f32] = bytemuck::cast_slice_mut(body.lidar_mut().unwrap());
        lidar.copy_from_slice(&c.lidar[i * 666..(i + 1) * 666]);
    }
    let frames: Vec<_> = c
        .headers
        .iter()
        .zip(&storage)
        .map(|(h, b)| (h, bytemuck::cast_slice::<u64, u8>(b)))
        .collect();
    let lanes = LaneFrames::new(layout, &frames);
    let device = select_device("flex").unwrap();
    for input in [
        NavInputConfig::default(),
        NavEncoderConfig::small(NavInputConfig::default(), 64).input,
    ] {
        let a = NavInput::from_crops(&c, layout, &input, &device).unwrap();
        let b = NavInput::from_steps(&lanes, (5, 1), layout, &input, &device).unwrap();
        assert_eq!((b.batch, b.crop_len), (5, 1));
        // Each form carries its images and its scans once: no comparison below is of nothing.
        assert!(a.images.is_some() != a.image_patches.is_some());
        assert!(a.lidar.is_some() != a.lidar_patches.is_some());
        assert_eq!(bits(a.images), bits(b.images));
        assert_eq!(bits(a.image_patches), bits(b.image_patches));
        assert_eq!(bits(a.lidar), bits(b.lidar));
        assert_eq!(bits(a.lidar_patches), bits(b.lidar_patches));
        assert_eq!(bits(Some(a.prev_action)), bits(Some(b.prev_action)));
        assert_eq!(bits(Some(a.bumped)), bits(Some(b.bumped)));
        assert_eq!(bits(Some(a.goal)), bits(Some(b.goal)));
    }
    // Five frames are not two crops of two steps.
    let e = NavInput::from_steps(&lanes, (2, 2), layout, &NavInputConfig::default(), &device)
        .unwrap_err();
    assert_eq!(e.to_string(), "5 observed steps are not 2 crops of 2");
}

#[test]
fn crops_become_pooled_stacked_images_and_scaled_vectors() {
    let (config, c) = crops(2, 3);
    let device = select_device("flex").unwrap();
    let input =
        NavInput::from_crops(&c, &config.layout, &NavInputConfig::default(), &device).unwrap();
    let images = input.images.clone().unwrap();
    assert_eq!(images.dims(), [6, 5, 16, 16]);
    let v = values(images);
    let at = |n: usize, ch: usize, y: usize, x: usize| v[((n * 5 + ch) * 16 + y) * 16 + x];
    assert_eq!(at(0, 0, 3, 3), 1.0, "red channel");
    assert_eq!(at(0, 1, 3, 3), 0.0, "green channel");
    assert_eq!(at(0, 3, 0, 0), 1.0, "far depth clamps to 1");
    assert_eq!(at(0, 3, 15, 0), 0.25, "2.5 m of 10");
    assert_eq!(
        at(0, 4, 0, 0),
        1.0,
        "mask: the left 16 columns pool to 4 tiles"
    );
    assert_eq!(at(0, 4, 0, 4), 0.0);
    assert_eq!(input.lidar.clone().unwrap().dims(), [6, 3, 222]);
    assert_eq!(values(input.lidar.clone().unwrap())[0], 0.5);
    // 0.25 m/s on [−0.1, 0.5] is 1/6 of the way up from the middle; −0.75 rad/s on ±1.5 is −0.5.
    let prev = values(input.prev_action.clone());
    assert!(
        (prev[0] - 1.0 / 6.0).abs() < 1e-6 && prev[1] == -0.5,
        "{prev:?}"
    );
    assert_eq!(values(input.bumped.clone())[..3], [0.0, 1.0, 0.0]);
    let goal = values(input.goal.clone());
    assert_eq!(goal[9 + 1], 1.0, "row 1 has goal 1");
    assert_eq!(goal.iter().sum::<f32>(), 6.0);
}

#[test]
fn a_missing_modality_and_a_bad_pooling_factor_are_refused() {
    let config = Config::from_toml("[layout]\nrgb = false\n", "test").unwrap();
    let c = CropBatch::new(&config.layout, 1, 2);
    let device = select_device("flex").unwrap();
    let err =
        NavInput::from_crops(&c, &config.layout, &NavInputConfig::default(), &device).unwrap_err();
    assert_eq!(err, NavInputError::Missing("rgb"));
    let (config, c) = crops(1, 2);
    let odd = NavInputConfig {
        image_scale: 3,
        ..NavInputConfig::default()
    };
    assert!(matches!(
        NavInput::from_crops(&c, &config.layout, &odd, &device),
        Err(NavInputError::Scale { .. })
    ));
}

#[test]
fn the_encoder_runs_along_each_crop_and_only_forwards_in_time() {
    let (config, mut c) = crops(2, 6);
    let device = select_device("flex").unwrap();
    let cfg = NavEncoderConfig::small(NavInputConfig::default(), 64);
    let encoder = cfg.init(&device);
    let features = |c: &CropBatch| {
        let input = NavInput::from_crops(c, &config.layout, &cfg.input, &device).unwrap();
        values(encoder.forward(&input))
    };
    let before = features(&c);
    assert_eq!(before.len(), 12 * 128);
    // Change step 3 of crop 1 (row 9).
    c.headers[9].goal_class = 8;
    c.lidar[9 * 666] = -4.0;
    let after = features(&c);
    let row = |v: &[f32], r: usize| v[r * 128..(r + 1) * 128].to_vec();
    for r in 0..9 {
        assert_eq!(
            row(&before, r),
            row(&after, r),
            "row {r} does not see a later step"
        );
    }
    for r in 9..12 {
        assert_ne!(row(&before, r), row(&after, r), "row {r} sees step 3");
    }
}

#[test]
fn a_navigation_update_gives_finite_losses_and_changes_the_policy() {
    let (config, c) = crops(4, 5);
    let device = select_device("flex").unwrap();
    let cfg = NavEncoderConfig::small(NavInputConfig::default(), 64);
    let sac_config = SacConfig {
        hidden: vec![32],
        ..SacConfig::default()
    };
    let mut sac = Sac::new(sac_config, 2, &device, 5, |d, s| cfg.init_seeded(d, s));
    let obs = NavInput::from_crops(&c, &config.layout, &cfg.input, sac.device()).unwrap();
    let batch = Transitions::with_input(&c, &cfg.input.actions, obs, sac.device()).unwrap();
    let inner = sac.device().clone().inner();
    let probe = NavInput::from_crops(&c, &config.layout, &cfg.input, &inner).unwrap();
    let before = values(sac.policy().mode(&probe));
    for _ in 0..3 {
        let s = sac.update(&batch);
        for v in [
            s.critic_loss,
            s.actor_loss,
            s.alpha_loss,
            s.alpha,
            s.entropy,
            s.q_mean,
        ] {
            assert!(v.is_finite(), "{s:?}");
        }
        assert_eq!(s.transitions, 16.0, "4 crops × 4 steps with a next step");
    }
    assert_ne!(before, values(sac.policy().mode(&probe)));
    assert_eq!(sac.updates(), 3);
}

/// Two learners with the same seed, built and trained at the same time on two threads (so
/// burn's shared generator is drawn from in an interleaved order), make bit-identical updates;
/// another seed gives other weights.
#[test]
fn navigation_learners_with_one_seed_agree_bit_for_bit_even_when_built_concurrently() {
    let run = |seed: u64| {
        std::thread::spawn(move || {
            let (config, c) = crops(2, 4);
            let device = select_device("flex").unwrap();
            let cfg = NavEncoderConfig::small(NavInputConfig::default(), 64);
            let sac_config = SacConfig {
                hidden: vec![16],
                ..SacConfig::default()
            };
            let mut sac = Sac::new(sac_config, 2, &device, seed, |d, s| cfg.init_seeded(d, s));
            let obs = NavInput::from_crops(&c, &config.layout, &cfg.input, sac.device()).unwrap();
            let batch = Transitions::with_input(&c, &cfg.input.actions, obs, sac.device()).unwrap();
            let mut losses = Vec::new();
            for _ in 0..2 {
                let s = sac.update(&batch);
                losses.extend([s.critic_loss, s.actor_loss, s.alpha_loss].map(f32::to_bits));
            }
            let inner = sac.device().clone().inner();
            let probe = NavInput::from_crops(&c, &config.layout, &cfg.input, &inner).unwrap();
            let mode: Vec<u32> = values(sac.policy().mode(&probe))
                .into_iter()
                .map(f32::to_bits)
                .collect();
            (losses, mode)
        })
    };
    let (a, b, other) = (run(11), run(11), run(12));
    let (a, b, other) = (a.join().unwrap(), b.join().unwrap(), other.join().unwrap());
    assert_eq!(a, b);
    assert_ne!(a.1, other.1);
}

/// The `paper` preset: a ResNet-50 with channels ÷ 4 on full-resolution images (stage outputs
/// 64…512, about 1.5 M parameters in the trunk), LSTM 512; one SAC update runs and changes the
/// policy.
#[test]
fn the_paper_preset_is_a_quarter_width_resnet50_with_an_lstm_of_512() {
    let resnet = ResNetConfig::resnet50(5, 4, 128);
    assert_eq!(
        (resnet.stem, resnet.widths.clone()),
        (16, vec![16, 32, 64, 128])
    );
    assert_eq!(resnet.blocks, vec![3, 4, 6, 3]);
    let device = select_device("flex").unwrap();
    use burn::module::Module;
    let trunk = resnet.init(&device);
    let params = trunk.num_params();
    assert!(
        (1_000_000..2_000_000).contains(&params),
        "{params} parameters"
    );
    let x = Tensor::<4>::zeros([3, 5, 64, 64], &device);
    assert_eq!(trunk.forward(x).dims(), [3, 128]);

    let config = Config::from_toml("[learner]\npreset = \"paper\"\n", "t").unwrap();
    let spec = NavNetSpec::from_config(&config);
    assert_eq!(spec.preset, NetPreset::Paper);
    assert_eq!(
        (spec.encoder.lstm, spec.encoder.input.image_scale),
        (512, 1)
    );
    assert_ne!(
        spec.hash(&config),
        NavNetSpec::from_config(&Config::load(None).unwrap()).hash(&config)
    );
    let (layout_config, c) = crops(2, 3);
    let mut sac = spec.sac(&config.learner, &device, 3);
    let batch = spec
        .transitions(&c, &layout_config.layout, sac.device())
        .unwrap();
    let inner = sac.device().clone().inner();
    let probe = NavInput::from_crops(&c, &config.layout, &spec.encoder.input, &inner).unwrap();
    let before = values(sac.policy().mode(&probe));
    let s = sac.update(&batch);
    assert!(
        s.critic_loss.is_finite() && s.actor_loss.is_finite(),
        "{s:?}"
    );
    assert_ne!(before, values(sac.policy().mode(&probe)));
}

/// With a burn-in of `n`, the features are the same values as without (the state is carried
/// through the warm-up steps), but no gradient reaches the warm-up steps' observations and
/// their transitions weigh nothing.
#[test]
fn burn_in_steps_warm_up_the_state_without_gradients_or_loss() {
    let (config, c) = crops(2, 6);
    let device = select_device("flex").unwrap().autodiff();
    let cfg = NavEncoderConfig::small(NavInputConfig::default(), 64);
    let encoder = cfg.init_seeded(&device, 4);
    let plain = NavInput::from_crops(&c, &config.layout, &cfg.input, &device).unwrap();
    let warm = plain.clone().with_burn_in(2);
    let bits = |t: Tensor<2>| values(t).into_iter().map(f32::to_bits).collect::<Vec<_>>();
    assert_eq!(
        bits(encoder.forward(&plain.inner())),
        bits(encoder.forward(&warm.inner()))
    );

    // The small preset reads its LiDAR unfolded: 73 patches of 3 × 5 values per step.
    let lidar = warm.lidar_patches.clone().unwrap().require_grad();
    let input = NavInput {
        lidar_patches: Some(lidar.clone()),
        ..warm
    };
    let grads = encoder.forward(&input).sum().backward();
    let g = values(lidar.grad(&grads).unwrap());
    let per_row = 73 * 3 * 5;
    for row in 0..12 {
        let norm: f32 = g[row * per_row..(row + 1) * per_row]
            .iter()
            .map(|v| v.abs())
            .sum();
        if row % 6 < 2 {
            assert_eq!(norm, 0.0, "row {row} is a warm-up step");
        } else {
            assert!(norm > 0.0, "row {row} is trained");
        }
    }

    let plain_w = Transitions::with_input(&c, &cfg.input.actions, (), &device).unwrap();
    let warm_w = Transitions::with_burn_in(&c, &cfg.input.actions, (), &device, 2).unwrap();
    let (pw, ww) = (values(plain_w.weight), values(warm_w.weight));
    for row in 0..12 {
        let expected = if row % 6 < 2 { 0.0 } else { pw[row] };
        assert_eq!(ww[row], expected, "row {row}");
    }
    assert!(Transitions::with_burn_in(&c, &cfg.input.actions, (), &device, 5).is_err());
}

/// Lane `k`'s body of a recognisable observation: images and LiDAR that differ per lane.
fn lane_frame(config: &Config, k: usize, step: usize) -> (sacnav_shared::FrameHeader, Vec<u64>) {
    let layout = &config.layout;
    let mut words = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut words);
    let mut view = layout.body_mut(body);
    for (i, v) in view.rgb_mut().unwrap().iter_mut().enumerate() {
        *v = ((i * (k + 3) + step * 7) % 251) as u8;
    }
    for (i, v) in view.depth_mut().unwrap().iter_mut().enumerate() {
        *v = ((i + k * 13 + step) % 97) as f32 / 10.0;
    }
    for (i, v) in view.mask_mut().unwrap().iter_mut().enumerate() {
        *v = u8::from((i + k + step).is_multiple_of(5));
    }
    for (i, point) in view.lidar_mut().unwrap().iter_mut().enumerate() {
        *point = [((i + 2 * k + step) % 80) as f32 / 10.0, 0.5, 0.2];
    }
    let mut header = sacnav_shared::FrameHeader::new(layout);
    header.goal_class = (k % 9) as u32;
    header.prev_action = [0.1 * k as f32, -0.2];
    (header, words)
}

/// The default config, its network, the CPU device and the weights of an untrained actor
/// drawn from `seed`.
fn untrained_actor(seed: u64) -> (Config, NavNetSpec, burn::tensor::Device, Vec<u8>) {
    let config = Config::load(None).unwrap();
    let spec = NavNetSpec::from_config(&config);
    let device = select_device("flex").unwrap();
    let sac = spec.sac(&config.learner, &device, seed);
    let blob = sacnav_policy::policy_to_bytes(&sac.policy()).unwrap();
    (config, spec, device, blob)
}

#[test]
fn a_stochastic_policys_actions_stay_inside_the_robots_asymmetric_speed_range() {
    use sacnav_policy::NavPolicy;
    let (config, spec, device, blob) = untrained_actor(3);
    let lanes = 64;
    let mut policy = NavPolicy::with_lanes(&spec, &config, &device, 9, lanes);
    policy.load(&blob, 1).unwrap();
    let frames: Vec<_> = (0..lanes).map(|k| lane_frame(&config, k, 0)).collect();
    let views: Vec<(&sacnav_shared::FrameHeader, &[u8])> = frames
        .iter()
        .map(|(h, b)| (h, bytemuck::cast_slice::<u64, u8>(b)))
        .collect();
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for _ in 0..4 {
        for a in policy.act_lanes(&views).unwrap() {
            for d in 0..2 {
                lo[d] = lo[d].min(a[d]);
                hi[d] = hi[d].max(a[d]);
            }
        }
    }
    let c = &config.sim;
    // The untrained actor's samples spread over a good part of [−1, 1] (a symmetric ±0.5 m/s
    // scale would send the lower ones below −0.1 m/s); on the robot's ranges they all fall
    // inside the limits: no mass of the actor's distribution lands on actions the robot cannot
    // take (and the critics never see).
    let (linear, angular) = ((lo[0], hi[0]), (lo[1], hi[1]));
    assert!(
        hi[0] - lo[0] > 0.2 && hi[1] - lo[1] > 1.0,
        "{linear:?} {angular:?}"
    );
    assert!(
        lo[0] >= -c.max_reverse && hi[0] <= c.max_linear,
        "linear {linear:?}"
    );
    assert!(
        lo[1] >= -c.max_angular && hi[1] <= c.max_angular,
        "angular {angular:?}"
    );
}

#[test]
fn a_batched_policy_acts_for_each_lane_as_a_policy_of_its_own() {
    use sacnav_policy::NavPolicy;
    let (config, spec, device, blob) = untrained_actor(11);
    let lanes = 3;
    let mut batched = NavPolicy::with_lanes(&spec, &config, &device, 5, lanes);
    batched.load(&blob, 1).unwrap();
    batched.set_deterministic(true);
    let mut single: Vec<NavPolicy> = (0..lanes)
        .map(|_| {
            let mut p = NavPolicy::new(&spec, &config, &device, 5);
            p.load(&blob, 1).unwrap();
            p.set_deterministic(true);
            p
        })
        .collect();
    let mut max_diff = 0f32;
    let mut spread = 0f32;
    for step in 0..4 {
        if step == 2 {
            // Lane 1 starts a new episode: only its state starts from zero.
            batched.reset_lane(1);
            single[1].reset();
        }
        let frames: Vec<_> = (0..lanes).map(|k| lane_frame(&config, k, step)).collect();
        let views: Vec<(&sacnav_shared::FrameHeader, &[u8])> = frames
            .iter()
            .map(|(h, b)| (h, bytemuck::cast_slice::<u64, u8>(b)))
            .collect();
        let together = batched.act_lanes(&views).unwrap();
        for (k, (h, b)) in views.iter().enumerate() {
            let alone = single[k].act(h, b).unwrap();
            for d in 0..2 {
                max_diff = max_diff.max((together[k][d] - alone[d]).abs());
            }
        }
        spread = spread.max((together[0][1] - together[2][1]).abs());
    }
    assert!(
        max_diff < 1e-4,
        "lanes differ from single policies by {max_diff}"
    );
    assert!(
        spread > 1e-4,
        "different observations should give different actions"
    );
    let e = batched.act_lanes(&[]).unwrap_err();
    assert!(e.to_string().contains("3 lanes"), "{e}");
}

#[test]
fn a_windowed_policy_acts_on_each_episodes_last_steps_alone() {
    use sacnav_policy::NavPolicy;
    let (config, spec, device, blob) = untrained_actor(13);
    let make = |config: &Config, lanes: usize| {
        let mut p = NavPolicy::with_lanes(&spec, config, &device, 5, lanes);
        p.load(&blob, 1).unwrap();
        p.set_deterministic(true);
        p
    };
    let mut windowed_config = config.clone();
    windowed_config.learner.act_window = 3;
    let (lanes, len) = (2, 3);
    let mut windowed = make(&windowed_config, lanes);
    let mut carried = make(&config, lanes);
    let close = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
    let (mut worst, mut apart) = (0f32, 0f32);
    for step in 0..8 {
        if step == 5 {
            // Lane 1 starts a new episode.
            windowed.reset_lane(1);
            carried.reset_lane(1);
        }
        let frames: Vec<_> = (0..lanes).map(|k| lane_frame(&config, k, step)).collect();
        let views: Vec<(&sacnav_shared::FrameHeader, &[u8])> = frames
            .iter()
            .map(|(h, b)| (h, bytemuck::cast_slice::<u64, u8>(b)))
            .collect();
        let w = windowed.act_lanes(&views).unwrap();
        let c = carried.act_lanes(&views).unwrap();
        for lane in 0..lanes {
            let start = if lane == 1 && step >= 5 { 5 } else { 0 };
            // What a policy that saw only the window's steps, from a zero state, does.
            let mut fresh = make(&config, 1);
            let mut alone = [0.0; 2];
            for s in start.max((step + 1).saturating_sub(len))..=step {
                let (h, b) = lane_frame(&config, lane, s);
                alone = fresh.act(&h, bytemuck::cast_slice(&b)).unwrap();
            }
            worst = worst.max(close(w[lane], alone));
            if step - start < len {
                worst = worst.max(close(w[lane], c[lane]));
            } else {
                apart = apart.max(close(w[lane], c[lane]));
            }
        }
    }
    assert!(
        worst < 1e-5,
        "the window's action differs from its steps' alone by {worst}"
    );
    assert!(
        apart > 1e-5,
        "past the window, the carried state acts otherwise ({apart})"
    );
}

#[test]
fn mutated_weight_blobs_fail_their_checksum_and_never_crash_the_policy_that_decodes_them() {
    use sacnav_policy::{NavPolicy, policy_to_bytes};
    use sacnav_shared::{SplitMix64, WeightsHeader};
    let config = Config::load(None).unwrap();
    let spec = NavNetSpec::from_config(&config);
    let device = select_device("flex").unwrap();
    let blob = policy_to_bytes(&spec.sac(&config.learner, &device, 3).policy()).unwrap();
    let header = WeightsHeader::new(1, &blob, 42);
    let mut policy = NavPolicy::new(&spec, &config, &device, 5);
    let mut rng = SplitMix64::new(0xB10B);
    let mut refused = 0;
    let mutations = 200;
    for i in 0..mutations {
        let mut m = blob.clone();
        let len = m.len() as u64;
        match i % 4 {
            0 => {
                for _ in 0..1 + rng.below(8) {
                    let bit = rng.below(len * 8);
                    m[(bit / 8) as usize] ^= 1 << (bit % 8);
                }
            }
            1 => m.truncate(rng.below(len) as usize),
            2 => {
                let run = 1 + rng.below(64);
                let start = rng.below(len - run);
                for b in &mut m[start as usize..(start + run) as usize] {
                    *b ^= (rng.next_u64() as u8) | 1;
                }
            }
            _ => {
                // Bytes inserted near the start, where the record's lengths and names are.
                let at = rng.below(len.min(256)) as usize;
                let junk: Vec<u8> = (0..1 + rng.below(16))
                    .map(|_| rng.next_u64() as u8)
                    .collect();
                m.splice(at..at, junk);
            }
        }
        assert!(
            !header.matches(&m, 42),
            "mutation {i} passed the blob's checksum"
        );
        // Decoded anyway (as a blob sealed anew by a faulty publisher would be): an error or
        // weights, never a panic.
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| policy.load(&m, 2)));
        match outcome {
            Ok(Err(_)) => refused += 1,
            Ok(Ok(())) => {}
            Err(_) => panic!("mutation {i} (kind {}) panicked the decoder", i % 4),
        }
    }
    assert!(
        refused >= mutations / 4,
        "only {refused} mutated blobs refused"
    );
    // The good weights still load and act.
    policy.load(&blob, 3).unwrap();
    let (h, body) = lane_frame(&config, 0, 0);
    let action = policy.act(&h, bytemuck::cast_slice(&body)).unwrap();
    assert!(action.iter().all(|a| a.is_finite()), "{action:?}");
    assert_eq!(policy.version(), 3);
}
