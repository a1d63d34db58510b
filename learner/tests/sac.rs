//! The SAC pieces on burn's CPU backend, and the pendulum reference check.

#![allow(clippy::unwrap_used)]

use burn::module::Module;
use burn::tensor::{Tensor, TensorData};
use sacnav_learner::{
    PendulumTrainerConfig, Sac, SacConfig, Transitions, next_step_features, polyak_update,
    select_device, train_pendulum,
};
use sacnav_policy::{StateInput, TwinCriticConfig};
use sacnav_shared::CropBatch;
use sacnav_shared::{ActionBound, Config, FrameFlags};

fn state_layout(crop_len: usize) -> Config {
    Config::from_toml(
        &format!(
            "[layout]\nrgb = false\ndepth = false\nmask = false\nlidar = false\nstate = 2\n[sampler]\ncrop_len = {crop_len}\n"
        ),
        "test",
    )
    .unwrap()
}

fn values(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap()
}

#[test]
fn transitions_mask_padding_truncation_and_crop_ends_and_stop_at_terminals() {
    let config = state_layout(4);
    let mut crops = CropBatch::new(&config.layout, 2, 4);
    // Crop 0: steps 0..3 real, step 2 terminal. Crop 1: two real steps, the second truncated,
    // then padding.
    for i in 0..8 {
        crops.state[2 * i] = i as f32;
        crops.state[2 * i + 1] = -(i as f32);
        crops.headers[i].action = [0.25 * i as f32, 0.0];
        crops.headers[i].reward = 10.0 + i as f32;
    }
    crops.valid = vec![1, 1, 1, 1, 1, 1, 0, 0];
    crops.headers[2].flags = FrameFlags::TERMINAL | FrameFlags::SUCCESS;
    crops.headers[5].flags = FrameFlags::TRUNCATED;
    let device = select_device("flex").unwrap();
    let t = Transitions::from_crops(&crops, &[ActionBound::symmetric(2.0)], &device).unwrap();
    assert_eq!(t.len(), 8);
    // Step 3 is the crop's last step (no next); 5 is truncated; 6 and 7 are padding.
    assert_eq!(values(t.weight), [1.0, 1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(t.weight_sum, 4.0);
    assert_eq!(values(t.not_done), [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    // An n-step target goes on from rows 0 and 1 (their next rows have targets); step 3 has
    // none, step 5 is truncated, then padding.
    assert_eq!(values(t.cont), [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let next = values(next_step_features(t.input.obs.clone(), t.batch, t.crop_len));
    assert_eq!(&next[0..2], &[1.0, -1.0]);
    assert_eq!(&next[8..10], &[5.0, -5.0]);
    assert_eq!(
        &next[6..8],
        &[0.0, 0.0],
        "no next observation past the crop"
    );
    let act = values(t.act);
    assert_eq!(act[1], 0.125);
    assert_eq!(act[7], 0.875);
    assert_eq!(values(t.reward)[4], 14.0);
    // One-step crops (the config refuses sampler.crop_len = 1, a batch made by hand need not)
    // hold no transition; an empty or inverted range is refused.
    let short = CropBatch::new(&config.layout, 2, 1);
    let unit = ActionBound::symmetric(1.0);
    assert!(Transitions::from_crops(&short, &[unit], &device).is_err());
    for bad in [ActionBound::symmetric(0.0), ActionBound::new(1.0, -1.0)] {
        assert!(Transitions::from_crops(&crops, &[bad], &device).is_err());
    }
}

#[test]
fn stored_twists_map_back_to_the_actions_the_policy_chose() {
    // The robot's default ranges: forward to 0.5 m/s, backward to 0.1 m/s, turns to 1.5 rad/s.
    let config = Config::load(None).unwrap();
    let bounds = config.sim.action_bounds();
    assert_eq!(bounds[0], ActionBound::new(-0.1, 0.5));
    let layout = state_layout(4);
    let mut crops = CropBatch::new(&layout.layout, 16, 4);
    let chosen: Vec<[f32; 2]> = (0..64)
        .map(|i| [-1.0 + i as f32 / 31.5, 1.0 - i as f32 / 31.5])
        .collect();
    for (i, a) in chosen.iter().enumerate() {
        // What the environment applies and stores: the policy's action on the robot's ranges.
        crops.headers[i].action = [bounds[0].to_env(a[0]), bounds[1].to_env(a[1])];
        assert!((-0.1..=0.5).contains(&crops.headers[i].action[0]));
        crops.valid[i] = 1;
    }
    let device = select_device("flex").unwrap();
    let t = Transitions::from_crops(&crops, &bounds, &device).unwrap();
    for (got, want) in values(t.act).chunks_exact(2).zip(&chosen) {
        assert!(
            (got[0] - want[0]).abs() < 1e-5 && (got[1] - want[1]).abs() < 1e-5,
            "{want:?} came back as {got:?}"
        );
    }
}

#[test]
fn polyak_moves_each_target_parameter_by_tau() {
    let device = select_device("flex").unwrap();
    let cfg = TwinCriticConfig {
        hidden: vec![8],
        ..TwinCriticConfig::new(3, 1)
    };
    let online = cfg.init_seeded(&device, 1);
    let target = cfg.init_seeded(&device, 2);
    let obs = Tensor::<2>::from_data(TensorData::new(vec![0.1f32, -0.2, 0.3], [1, 3]), &device);
    let act = Tensor::<2>::from_data(TensorData::new(vec![0.5f32], [1, 1]), &device);
    let q = |c: &sacnav_policy::TwinCritic| {
        let (a, _) = c.forward(obs.clone(), act.clone());
        a.into_scalar::<f32>()
    };
    let (q_online, q_target) = (q(&online), q(&target));
    assert_ne!(q_online, q_target);
    // τ = 1 copies the online network; τ = 0 keeps the target.
    assert_eq!(q(&polyak_update(target.clone(), &online, 1.0)), q_online);
    assert_eq!(q(&polyak_update(target.clone(), &online, 0.0)), q_target);
    let half = polyak_update(target.clone(), &online, 0.5);
    let twice = polyak_update(half, &online, 0.5);
    let moved = q(&twice);
    assert!(
        (moved - q_online).abs() < (q_target - q_online).abs(),
        "{q_target} -> {moved}, online {q_online}"
    );
    assert_eq!(online.num_params(), twice.num_params());
}

fn tiny_run(seed: u64) -> Vec<u32> {
    let device = select_device("flex").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let config = PendulumTrainerConfig {
        steps: 260,
        learning_starts: 200,
        batch: 4,
        crop_len: 8,
        seed,
        sac: SacConfig {
            hidden: vec![16],
            ..SacConfig::default()
        },
        ..PendulumTrainerConfig::default()
    };
    let report = train_pendulum(&config, dir.path(), &device, |_, _, _| {}).unwrap();
    assert_eq!(report.updates, 61);
    let s = report.last_update;
    [
        s.critic_loss,
        s.actor_loss,
        s.alpha_loss,
        s.alpha,
        s.entropy,
        s.q_mean,
    ]
    .into_iter()
    .chain(report.returns)
    .map(f32::to_bits)
    .collect()
}

#[test]
fn the_same_seed_gives_bit_identical_updates() {
    let a = tiny_run(11);
    assert_eq!(a, tiny_run(11));
    assert_ne!(a, tiny_run(12));
}

#[test]
fn sac_learns_the_pendulum_swing_up() {
    let device = select_device("flex").unwrap();
    let dir = tempfile::tempdir().unwrap();
    // The full check (`scripts/pendulum.sh`) runs 20,000 steps with 256-wide layers; this one
    // is shorter and narrower to keep the suite fast.
    let config = PendulumTrainerConfig {
        steps: 7_000,
        sac: SacConfig {
            hidden: vec![128, 128],
            ..SacConfig::default()
        },
        ..PendulumTrainerConfig::default()
    };
    let report = train_pendulum(&config, dir.path(), &device, |_, _, _| {}).unwrap();
    let first: f32 = report.returns[..5].iter().sum::<f32>() / 5.0;
    eprintln!(
        "pendulum: first 5 episodes {first:.1}, last 10 {:.1}, {:.1} updates/s",
        report.final_mean_return, report.updates_per_s
    );
    assert!(first < -900.0, "random start scored {first}");
    assert!(
        report.final_mean_return > -600.0,
        "no clear learning: {:?}",
        report.curve
    );
    let alpha = report.last_update.alpha;
    assert!(alpha.is_finite() && alpha > 0.0 && alpha < 1.0, "{alpha}");
}

#[test]
fn an_unknown_device_is_refused_by_name() {
    let err = select_device("tpu").unwrap_err().to_string();
    assert!(err.contains("tpu") && err.contains("flex"), "{err}");
}

#[test]
fn a_fresh_sac_acts_within_the_limits() {
    let device = select_device("flex").unwrap();
    let mut sac = Sac::for_states(SacConfig::default(), 3, 2, &device, 1);
    let inner = sac.device().clone().inner();
    let obs = Tensor::<2>::from_data(TensorData::new(vec![0.0f32; 30], [10, 3]), &inner);
    let noise = sac.noise(10, &inner);
    let (a, logp) = sac.policy().sample(&StateInput { obs }, noise);
    assert!(values(a).iter().all(|v| v.abs() < 1.0));
    assert!(values(logp).iter().all(|v| v.is_finite()));
    assert!((sac.alpha() - 1.0).abs() < 1e-6);
}

#[test]
fn frozen_critic_heads_pass_gradients_to_the_action_only() {
    use burn::optim::GradientsParams;
    let device = select_device("flex").unwrap().autodiff();
    let critic = TwinCriticConfig {
        hidden: vec![8],
        ..TwinCriticConfig::new(3, 1)
    }
    .init_seeded(&device, 4);
    let obs = Tensor::<2>::from_data(TensorData::new(vec![0.1f32, 0.2, 0.3], [1, 3]), &device);
    let act = Tensor::<2>::from_data(TensorData::new(vec![0.5f32], [1, 1]), &device).require_grad();
    let (q, _) = critic.clone().no_grad().forward(obs.clone(), act.clone());
    let grads = q.sum().backward();
    assert!(act.grad(&grads).is_some(), "the action gets a gradient");
    assert!(
        GradientsParams::from_grads(grads, &critic).is_empty(),
        "no gradient reaches the critic's parameters"
    );
    // Without freezing they do get one.
    let (q, _) = critic.forward(obs, act);
    assert!(!GradientsParams::from_grads(q.sum().backward(), &critic).is_empty());
}

#[test]
fn a_saved_and_reloaded_learner_continues_bit_for_bit() {
    let config = state_layout(6);
    let mut crops = CropBatch::new(&config.layout, 3, 6);
    for i in 0..18 {
        crops.state[2 * i] = (i as f32 * 0.37).sin();
        crops.state[2 * i + 1] = (i as f32 * 0.11).cos();
        crops.headers[i].action = [(i as f32 * 0.5).sin(), 0.0];
        crops.headers[i].reward = -(i as f32 % 5.0);
        crops.valid[i] = 1;
    }
    let device = select_device("flex").unwrap();
    let cfg = SacConfig {
        hidden: vec![16],
        ..SacConfig::default()
    };
    let batch = |sac: &Sac<sacnav_policy::StateEncoder>| {
        Transitions::from_crops(&crops, &[ActionBound::symmetric(1.0)], sac.device()).unwrap()
    };
    let bits = |s: sacnav_learner::SacStats| {
        [
            s.critic_loss,
            s.actor_loss,
            s.alpha_loss,
            s.alpha,
            s.entropy,
            s.q_mean,
        ]
        .map(f32::to_bits)
    };
    let mut straight = Sac::for_states(cfg.clone(), 2, 1, &device, 9);
    let mut expected = Vec::new();
    for _ in 0..6 {
        let b = batch(&straight);
        expected.push(bits(straight.update(&b)));
    }
    let mut first = Sac::for_states(cfg.clone(), 2, 1, &device, 9);
    for _ in 0..3 {
        let b = batch(&first);
        first.update(&b);
    }
    let dir = tempfile::tempdir().unwrap();
    first.save(dir.path()).unwrap();
    drop(first);
    // A learner built with another seed takes everything from the checkpoint.
    let mut resumed = Sac::for_states(cfg, 2, 1, &device, 1234)
        .load(dir.path())
        .unwrap();
    assert_eq!(resumed.updates(), 3);
    for e in &expected[3..] {
        let b = batch(&resumed);
        assert_eq!(&bits(resumed.update(&b)), e);
    }
    // A damaged checkpoint is an error, not a panic.
    std::fs::write(dir.path().join("critic.bpk"), b"garbage").unwrap();
    let again = Sac::for_states(SacConfig::default(), 2, 1, &device, 1);
    assert!(again.load(dir.path()).is_err());
}

#[test]
fn n_step_targets_change_the_critic_loss_and_nothing_else() {
    let config = state_layout(6);
    let mut crops = CropBatch::new(&config.layout, 3, 6);
    for i in 0..18 {
        crops.state[2 * i] = (i as f32 * 0.29).sin();
        crops.state[2 * i + 1] = (i as f32 * 0.13).cos();
        crops.headers[i].action = [(i as f32 * 0.7).sin(), 0.0];
        crops.headers[i].reward = 1.0 + (i % 4) as f32;
        crops.valid[i] = 1;
    }
    let device = select_device("flex").unwrap();
    let update = |n_step: usize, crops: &CropBatch| {
        let cfg = SacConfig {
            hidden: vec![16],
            n_step,
            ..SacConfig::default()
        };
        let mut sac = Sac::for_states(cfg, 2, 1, &device, 4);
        let b = Transitions::from_crops(crops, &[ActionBound::symmetric(1.0)], sac.device());
        sac.update(&b.unwrap())
    };
    let (one, three) = (update(1, &crops), update(3, &crops));
    // Rewards of 1 to 4 a step against values near 0: three of them make a larger target.
    assert!(
        three.critic_loss > 2.0 * one.critic_loss,
        "{} against {}",
        three.critic_loss,
        one.critic_loss
    );
    assert_eq!(one.actor_loss.to_bits(), three.actor_loss.to_bits());
    assert_eq!(one.q_mean.to_bits(), three.q_mean.to_bits());
    // Where every step ends its episode there is nothing to sum: the targets are the same.
    for h in &mut crops.headers {
        h.flags = FrameFlags::TERMINAL;
    }
    let (one, three) = (update(1, &crops), update(3, &crops));
    assert_eq!(one.critic_loss.to_bits(), three.critic_loss.to_bits());
}

#[test]
fn the_prefetcher_delivers_sampled_batches_and_reports_an_empty_store() {
    use sacnav_learner::CropPrefetcher;
    use sacnav_shared::{FrameHeader, frame_checksum};
    use sacnav_store::CropSampler;
    use sacnav_store::{OpenUnroll, SampleError, ShardStore};
    let config = Config::from_toml(
        "[layout]\nrgb = false\ndepth = false\nmask = false\nlidar = false\nstate = 2\n\
         [replay]\nstorage = \"dir\"\ncapacity_mib = 4\nshard_count = 1\n",
        "test",
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (mut store, _) = ShardStore::open_dir(dir.path(), &config).unwrap();
    let layout = config.layout.clone();
    // An empty store: the error comes through, then the prefetcher stays closed.
    let sampler = CropSampler::open_dir(dir.path(), Some(&layout), 1).unwrap();
    let mut empty = CropPrefetcher::spawn(sampler, CropBatch::new(&layout, 2, 4));
    assert!(matches!(empty.next_batch(), Err(SampleError::Empty)));
    assert!(empty.next_batch().is_err());
    drop(empty);
    let mut body = vec![0u8; layout.body_bytes()];
    for episode in 0..4u64 {
        let mut unroll = OpenUnroll::new(0, episode, 0);
        for step in 0..10u32 {
            let mut h = FrameHeader::new(&layout);
            h.episode_id = episode;
            h.step = step;
            layout.body_mut(&mut body).state_mut().unwrap()[0] =
                (episode * 100 + u64::from(step)) as f32;
            h.checksum = frame_checksum(&h, &body);
            store.push_frame(&mut unroll, &h, &body).unwrap();
        }
        store.commit(unroll, 0);
    }
    let sampler = CropSampler::open_dir(dir.path(), Some(&layout), 1).unwrap();
    let mut prefetch = CropPrefetcher::spawn(sampler, CropBatch::new(&layout, 3, 4));
    for _ in 0..6 {
        let batch = prefetch.next_batch().unwrap();
        for (i, h) in batch.headers.iter().enumerate() {
            assert_eq!(batch.valid[i], 1, "every crop fits in an episode of 10");
            assert_eq!(
                batch.state[2 * i],
                (h.episode_id * 100 + u64::from(h.step)) as f32
            );
        }
        prefetch.recycle(batch);
    }
    let t = std::time::Instant::now();
    drop(prefetch);
    assert!(
        t.elapsed() < std::time::Duration::from_secs(2),
        "the sampler thread stops"
    );
}
