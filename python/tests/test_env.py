"""NavVectorEnv and NavEnv: spaces, zero-copy observations, autoreset, determinism, and the
Gymnasium registrations and checker."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sacnav


def forward(n: int) -> np.ndarray:
    return np.tile(np.array([[0.3, 0.2]], np.float32), (n, 1))


def test_spaces_and_shapes(config_file):
    env = sacnav.NavVectorEnv(config=config_file, num_envs=3)
    obs, info = env.reset(seed=5)
    assert obs["rgb"].shape == (3, 64, 64, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (3, 64, 64) and obs["depth"].dtype == np.float32
    assert obs["mask"].shape == (3, 64, 64) and obs["mask"].dtype == np.uint8
    assert obs["lidar"].shape == (3, sacnav.LIDAR_RAYS, 3) and obs["lidar"].dtype == np.float32
    assert obs["goal"].shape == (3,) and obs["goal"].dtype == np.int64
    assert env.observation_space.contains(obs)
    assert env.single_action_space.shape == (2,)
    low, high = env.single_action_space.low, env.single_action_space.high
    assert (low < 0).all() and (high > 0).all()
    assert list(info["episode_id"]) == [5, 5, 5]
    # A camera that sees something: images are not blank, depth is in metres.
    assert obs["rgb"].std() > 1.0
    assert 0.0 < float(obs["depth"].max()) < 50.0
    env.close()


def test_observations_are_views_of_the_env_buffers(config_file):
    env = sacnav.NavVectorEnv(config=config_file, num_envs=2)
    obs, _ = env.reset(seed=1)
    rgb = obs["rgb"]
    assert not rgb.flags.writeable and not rgb.flags.owndata
    before = rgb.copy()
    obs2, *_ = env.step(forward(2))
    # The same memory, rewritten in place by the step.
    assert np.shares_memory(obs2["rgb"], rgb)
    assert np.array_equal(rgb, obs2["rgb"])
    assert not np.array_equal(before, obs2["rgb"])
    with pytest.raises(ValueError):
        rgb[0, 0, 0, 0] = 1
    copies = sacnav.NavVectorEnv(config=config_file, num_envs=2, copy=True)
    o1, _ = copies.reset(seed=1)
    o2, *_ = copies.step(forward(2))
    assert o1["rgb"].flags.owndata and not np.shares_memory(o1["rgb"], o2["rgb"])
    assert np.array_equal(o1["rgb"], before)
    env.close()
    copies.close()


def test_same_seed_same_frames_bit_for_bit(config_file):
    def run():
        env = sacnav.NavVectorEnv(config=config_file, num_envs=2, copy=True)
        obs, _ = env.reset(seed=3)
        frames = [obs]
        rng = np.random.default_rng(0)
        for _ in range(12):
            a = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
            obs, r, *_ = env.step(a)
            frames.append({**obs, "reward": r})
        env.close()
        return frames

    a, b = run(), run()
    for fa, fb in zip(a, b):
        for k in fa:
            x, y = np.asarray(fa[k]), np.asarray(fb[k])
            if x.dtype == np.float32:
                assert np.array_equal(x.view(np.uint32), y.view(np.uint32)), k
            else:
                assert np.array_equal(x, y), k


def test_autoreset_next_step_and_episode_end_info(config_file):
    env = sacnav.NavVectorEnv(config=config_file, num_envs=2)
    env.reset(seed=0)
    steps = np.zeros(2, int)
    ended = None
    for _ in range(31):
        obs, reward, terminated, truncated, info = env.step(forward(2))
        steps += 1
        done = terminated | truncated
        if done.any():
            ended = (done, info, terminated)
            break
    assert ended is not None, "no episode ended within collect_steps = 30"
    done, info, terminated_at_end = ended
    k = int(np.flatnonzero(done)[0])
    assert info["_success"][k] and info["_spl"][k]
    assert info["steps"][k] <= 30
    assert 0.0 <= info["spl"][k] <= 1.0
    # Success is what terminates an episode; the step limit truncates it.
    assert bool(info["success"][k]) == bool(terminated_at_end[k])
    assert info["episode_id"][k] == 0
    # The next step starts the next episode: reward 0, not done, no episode-end info.
    obs, reward, terminated, truncated, info2 = env.step(forward(2))
    assert reward[k] == 0.0 and not terminated[k] and not truncated[k]
    assert not info2.get("_success", np.zeros(2, bool))[k]
    # Its observation is the start of episode 1 of that stream, as a fresh env shows it.
    fresh = sacnav.NavVectorEnv(config=config_file, num_envs=2, copy=True)
    fresh_obs, _ = fresh.reset(seed=1)
    assert np.array_equal(obs["rgb"][k], fresh_obs["rgb"][k])
    assert np.array_equal(obs["lidar"][k].view(np.uint32), fresh_obs["lidar"][k].view(np.uint32))
    env.close()
    fresh.close()


def test_gymnasium_make_and_check_env():
    env = gymnasium.make("sacnav/Easy-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=2)
    assert env.observation_space.contains(obs)
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert isinstance(r, float)
    env.close()
    vec = gymnasium.make_vec("sacnav/ObjectNav-v0", num_envs=2)
    obs, _ = vec.reset(seed=0)
    assert obs["rgb"].shape[0] == 2
    vec.close()


def test_held_out_split_runs_the_fixed_episode_set(config_file):
    env = sacnav.NavVectorEnv(config=config_file, num_envs=2, split="test", episodes_per_floor=1)
    assert env.core.episode_set_len == 12
    _, info = env.reset()
    assert list(info["episode_index"]) == [0, 1]
    again = sacnav.NavVectorEnv(config=config_file, num_envs=2, split="test", episodes_per_floor=1)
    _, info2 = again.reset()
    assert list(info2["home"]) == list(info["home"])
    assert list(info2["goal"]) == list(info["goal"])
    assert env.core.max_steps == 40
    env.close()
    again.close()


def test_evaluate_scores_a_callable_on_every_episode(config_file):
    calls = []

    def policy(obs):
        calls.append(len(obs["goal"]))
        return np.tile(np.array([[0.4, 0.0]], np.float32), (len(obs["goal"]), 1))

    result = sacnav.evaluate(
        policy, split="validation", config=config_file, num_envs=3, episodes_per_floor=1
    )
    assert len(result.episodes) == 12
    assert sorted(e["episode_index"] for e in result.episodes) == list(range(12))
    assert 0.0 <= result.success_rate <= 1.0 and 0.0 <= result.spl <= result.success_rate
    assert result.success_rate == np.mean([e["success"] for e in result.episodes])
    assert set(calls) == {3}
