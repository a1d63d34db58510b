"""The package in a live pipeline: a Python collector's frames are a Rust collector's, bit
for bit; crops sampled while a Rust replay writes pass the store's checks; a SIGKILLed
Python collector loses no committed unroll."""

from __future__ import annotations

import json
import signal
import subprocess
import textwrap
from collections import defaultdict

import numpy as np

import sacnav
from conftest import PYTHON, binary, wait_for


def stored_frames(run_dir):
    """Every committed frame of the run's store: {(collector, episode, step): (header, body,
    arrays of the step)}."""
    replay = sacnav.Replay(run_dir)
    frames = {}
    for u in replay.unrolls():
        assert u["bad_frames"] == 0, u
        crops = replay.read_unroll(u["seq"])
        assert crops is not None
        arrays = crops.arrays()
        for t in range(u["len"]):
            header, body = crops.frame_bytes(0, t)
            key = (u["collector_id"], u["episode_id"], u["first_step"] + t)
            frames[key] = (header, body, {k: v[0, t].copy() for k, v in arrays.items()})
    return frames


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype == np.float32:
        return np.array_equal(a.view(np.uint32), b.view(np.uint32))
    return np.array_equal(a, b)


def test_python_collector_frames_equal_the_rust_collectors(replay_factory, config_file):
    # A Rust collector: 2 environments, random policy, 70 steps, episodes from 0.
    rust = replay_factory("rust")
    subprocess.run(
        [binary("sacnav-collector"), "--dir", str(rust.run_dir), "--config", str(config_file),
         "--source", "sim", "--envs", "2", "--id", "0", "--frames", "70", "--first-episode", "0"],
        check=True, capture_output=True, timeout=300,
    )
    wait_for(lambda: sacnav.Replay(rust.run_dir).stats()["inserted_frames"] >= 60, 60,
             "the Rust collector's frames")
    rust.stop()
    expected = stored_frames(rust.run_dir)
    episodes = defaultdict(set)
    for cid, ep, _ in expected:
        episodes[cid].add(ep)
    assert set(episodes) == {0, 1} and all(len(e) >= 2 for e in episodes.values())

    # The same environments from Python, driven with the Rust collector's actions, publishing
    # into a second run.
    py_run = replay_factory("python")
    publisher = sacnav.FramePublisher(py_run.run_dir, collector_id=0, num_envs=2,
                                      config=str(config_file))
    env = sacnav.NavVectorEnv(config=config_file, num_envs=2, seed=0, publisher=publisher)
    obs, _ = env.reset(seed=0)
    last_episode = {k: max(episodes[k]) for k in (0, 1)}
    at = {k: (0, 0) for k in (0, 1)}
    pending_reset = np.zeros(2, bool)
    compared = 0
    while any(at[k][0] <= last_episode[k] for k in (0, 1)):
        actions = np.zeros((2, 2), np.float32)
        for k in (0, 1):
            key = (k, *at[k])
            if not pending_reset[k] and key in expected:
                _, _, stored = expected[key]
                for m in ("rgb", "depth", "mask", "lidar"):
                    assert same_bits(obs[m][k], stored[m]), (key, m)
                assert obs["goal"][k] == stored["goal"]
                assert same_bits(obs["prev_action"][k], stored["prev_action"]), key
                compared += 1
                actions[k] = stored["action"]
        obs, reward, terminated, truncated, info = env.step(actions)
        for k in (0, 1):
            ep, step = at[k]
            if pending_reset[k]:
                at[k] = (ep + 1, 0)
                pending_reset[k] = False
                continue
            key = (k, ep, step)
            if key in expected:
                assert same_bits(np.float32(reward[k]), expected[key][2]["reward"]), key
            at[k] = (ep, step + 1)
            pending_reset[k] = terminated[k] or truncated[k]
    # Every stored frame of the Rust collector (2 environments × 70 steps) was compared.
    assert compared == len(expected) >= 100
    frames_sent = publisher.stats()["frames"]
    wait_for(lambda: sacnav.Replay(py_run.run_dir).stats()["inserted_frames"] >= len(expected),
             60, "the Python collector's frames")
    env.close()
    publisher.close()
    py_run.stop()
    published = stored_frames(py_run.run_dir)
    assert frames_sent >= len(expected)
    for key, (header, body, _) in expected.items():
        assert key in published, key
        assert published[key][0] == header, key
        assert published[key][1] == body, key


def test_sample_while_a_rust_replay_writes(replay_factory, config_file):
    run = replay_factory()
    collector = subprocess.Popen(
        [binary("sacnav-collector"), "--dir", str(run.run_dir), "--config", str(config_file),
         "--source", "synthetic", "--id", "3", "--seconds", "20"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    try:
        wait_for(lambda: (run.run_dir / "shards").exists()
                 and sacnav.Replay(run.run_dir).stats()["live_unrolls"] > 2, 60, "unrolls")
        replay = sacnav.Replay(run.run_dir, config=str(config_file), seed=7)
        out = replay.sample(8, 20)
        arrays = out.arrays()
        rgb = arrays["rgb"]
        assert rgb.shape == (8, 20, 64, 64, 3) and arrays["action"].shape == (8, 20, 2)
        checked = 0
        for _ in range(60):
            again = replay.sample(8, 20, out=out)
            assert again is out
            assert out.check() == []
            checked += int(arrays["valid"].sum())
        # The arrays are views of the batch's buffers: the refills show through them.
        assert np.shares_memory(out.arrays()["rgb"], rgb)
        info = out.info()
        assert all(i["collector_id"] == 3 for i in info)
        valid = arrays["valid"].astype(bool)
        assert (arrays["collector_id"][valid] == 3).all()
        steps = arrays["step"]
        for b, i in enumerate(info):
            n = i["len"]
            assert list(steps[b, :n]) == list(range(i["first_step"], i["first_step"] + n))
        stats = replay.stats()
        assert stats["sampled_crops"] == 8 * 61 and stats["inserted_frames"] > 0
        assert checked > 0
    finally:
        collector.kill()
        collector.wait()


KILLED_COLLECTOR = textwrap.dedent(
    """
    import sys, numpy as np, sacnav
    run_dir, config = sys.argv[1], sys.argv[2]
    pub = sacnav.FramePublisher(run_dir, collector_id=2, num_envs=2, config=config)
    env = sacnav.NavVectorEnv(config=config, num_envs=2, collector_id=2, publisher=pub)
    env.reset(seed=11)
    rng = np.random.default_rng(0)
    while True:
        env.step(rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32))
    """
)


def test_sigkilled_python_collector_loses_no_committed_unroll(replay_factory, config_file):
    run = replay_factory()
    proc = subprocess.Popen([PYTHON, "-c", KILLED_COLLECTOR, str(run.run_dir), str(config_file)],
                            stderr=subprocess.PIPE)
    try:
        wait_for(lambda: (run.run_dir / "shards").exists()
                 and sacnav.Replay(run.run_dir).stats()["inserted_unrolls"] >= 4, 120,
                 "the Python collector's unrolls")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    before = {u["seq"] for u in sacnav.Replay(run.run_dir).unrolls()}
    # The killed collector's ids are free again once its node is found dead.
    again = sacnav.FramePublisher(run.run_dir, collector_id=2, num_envs=2, config=str(config_file))
    again.close()
    run.stop()
    after = {u["seq"] for u in sacnav.Replay(run.run_dir).unrolls()}
    assert before <= after
    verify = subprocess.run([binary("sacnav-replay"), "verify", "--dir", str(run.run_dir)],
                            capture_output=True, text=True)
    report = json.loads(verify.stdout)
    assert verify.returncode == 0, report
    assert report["unrolls"] >= 4 and report["bad_frames"] == 0
