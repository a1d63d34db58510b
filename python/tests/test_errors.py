"""Bad input gets an exception that names it, never a crash of the interpreter."""

from __future__ import annotations

import numpy as np
import pytest

import sacnav
from conftest import TEST_TOML


@pytest.fixture
def env(config_file):
    e = sacnav.NavVectorEnv(config=config_file, num_envs=2)
    e.reset(seed=0)
    yield e
    e.close()


def test_wrong_action_shape(env):
    with pytest.raises(ValueError, match=r"shape \(2, 2\).*got \[3, 2\]"):
        env.step(np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, np.float32))


def test_wrong_action_dtype(env):
    with pytest.raises(TypeError, match="dtype int64"):
        env.step(np.zeros((2, 2), np.int64))
    with pytest.raises(TypeError, match="float32 or float64"):
        env.step(np.array([["a", "b"], ["c", "d"]]))


def test_nan_action(env):
    bad = np.zeros((2, 2), np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\].*not finite"):
        env.step(bad)
    # The env is unharmed: a good step still works.
    env.step(np.zeros((2, 2), np.float64))


def test_step_after_close(config_file):
    e = sacnav.NavVectorEnv(config=config_file, num_envs=1)
    e.reset()
    e.close()
    with pytest.raises(sacnav.ClosedError):
        e.step(np.zeros((1, 2), np.float32))
    with pytest.raises(sacnav.ClosedError):
        e.reset()


def test_bad_constructor_arguments(config_file, tmp_path):
    with pytest.raises(ValueError, match="split"):
        sacnav.NavVectorEnv(config=config_file, split="holdout")
    with pytest.raises(ValueError, match="collisions"):
        sacnav.NavVectorEnv(config=config_file, collisions="bounce")
    with pytest.raises(ValueError, match="num_envs"):
        sacnav.NavVectorEnv(config=config_file, num_envs=0)
    bad = tmp_path / "bad.toml"
    bad.write_text("[sim]\nmax_linear = -1.0\n")
    with pytest.raises(sacnav.ConfigError, match="sim.max_linear"):
        sacnav.NavVectorEnv(config=bad)
    with pytest.raises(sacnav.ConfigError, match="nowhere.toml"):
        sacnav.NavVectorEnv(config=tmp_path / "nowhere.toml")


def test_run_dir_without_a_store(tmp_path):
    with pytest.raises(sacnav.StoreNotFoundError, match="no replay store"):
        sacnav.Replay(tmp_path)
    with pytest.raises(sacnav.StoreNotFoundError):
        sacnav.Replay(tmp_path / "missing")


def test_store_of_another_layout(replay_factory, tmp_path):
    run = replay_factory()
    run.stop()
    other = tmp_path / "other.toml"
    other.write_text(TEST_TOML + "\n[layout]\nwidth = 32\nheight = 32\n")
    with pytest.raises(sacnav.LayoutMismatchError) as e:
        sacnav.Replay(run.run_dir, config=str(other))
    assert "64x64" in str(e.value) and "32x32" in str(e.value)
    with pytest.raises(sacnav.LayoutMismatchError, match="32x32"):
        sacnav.FramePublisher(run.run_dir, config=str(other))


def test_collector_id_in_use(replay_factory, config_file):
    run = replay_factory()
    first = sacnav.FramePublisher(run.run_dir, collector_id=1, config=str(config_file))
    with pytest.raises(sacnav.CollectorIdInUseError, match="collector id 1"):
        sacnav.FramePublisher(run.run_dir, collector_id=1, config=str(config_file))
    first.close()


def test_publisher_without_a_replay_times_out(tmp_path, config_file):
    pub = sacnav.FramePublisher(tmp_path / "run", collector_id=0, config=str(config_file),
                                timeout_s=0.5)
    env = sacnav.NavVectorEnv(config=config_file, num_envs=1, publisher=pub)
    env.reset()
    with pytest.raises(sacnav.ReplayTimeoutError, match="no replay"):
        env.step(np.zeros((1, 2), np.float32))
    env.close()
    pub.close()
    with pytest.raises(sacnav.ClosedError):
        sacnav.NavVectorEnv(config=config_file, num_envs=1).core.step(
            np.zeros((1, 2), np.float32), pub
        )


def test_publisher_of_other_ids_is_refused(tmp_path, config_file):
    pub = sacnav.FramePublisher(tmp_path / "run", collector_id=4, num_envs=2,
                                config=str(config_file))
    with pytest.raises(ValueError, match="collector ids"):
        sacnav.NavVectorEnv(config=config_file, num_envs=2, publisher=pub)
    pub.close()


def test_bad_sample_arguments(replay_factory):
    run = replay_factory()
    run.stop()
    replay = sacnav.Replay(run.run_dir)
    with pytest.raises(ValueError, match="crop_len"):
        replay.sample(4, 1)
    with pytest.raises(sacnav.SacnavError, match="no committed unroll"):
        replay.sample(4, 20)


def test_the_package_imports_without_gymnasium():
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "import sacnav\n"
        "assert sacnav.Replay and sacnav.FramePublisher and sacnav.WeightsPublisher\n"
        "try:\n"
        "    sacnav.NavVectorEnv\n"
        "except ImportError as e:\n"
        "    assert 'needs Gymnasium' in str(e), e\n"
        "else:\n"
        "    raise AssertionError('NavVectorEnv without Gymnasium')\n"
    )
    import subprocess

    from conftest import PYTHON

    subprocess.run([PYTHON, "-c", code], check=True, capture_output=True, timeout=60)
