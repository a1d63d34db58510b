"""The Python package's figures for `sacnav-bench --python`: a NavVectorEnv stepped with
uniform random actions, crops sampled through sacnav.Replay, and a Python collector
publishing into a live replay. Prints one JSON object."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import sacnav


def random_steps(env, frames: int) -> tuple[int, float]:
    """Steps `env` with uniform random actions for `frames` frames; (steps, seconds)."""
    low, high = env.single_action_space.low, env.single_action_space.high
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    steps = max(1, frames // env.num_envs)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(rng.uniform(low, high, size=(env.num_envs, 2)).astype(np.float32))
    return steps, time.perf_counter() - start


def env_figures(envs: int, frames: int, config: str | None) -> dict:
    env = sacnav.NavVectorEnv(config=config, num_envs=envs)
    steps, secs = random_steps(env, frames)
    env.close()
    return {"envs": envs, "steps": steps, "steps_per_s": steps * envs / secs}


def publish_figures(run_dir: str, envs: int, frames: int, first_id: int) -> dict:
    publisher = sacnav.FramePublisher(run_dir, collector_id=first_id, num_envs=envs)
    env = sacnav.NavVectorEnv(num_envs=envs, collector_id=first_id, publisher=publisher)
    _, secs = random_steps(env, frames)
    sent = publisher.stats()["frames"]
    env.close()
    publisher.close()
    return {"envs": envs, "frames": sent, "frames_per_s": sent / secs}


def sample_figures(run_dir: str, batch: int, crop_len: int, seconds: float) -> dict:
    replay = sacnav.Replay(run_dir, seed=7)
    out = replay.sample(batch, crop_len)
    for _ in range(5):
        replay.sample(batch, crop_len, out=out)
    batches = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        replay.sample(batch, crop_len, out=out)
        batches += 1
    secs = time.perf_counter() - start
    return {"batches": batches, "crops_per_s": batches * batch / secs}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    sub = p.add_subparsers(dest="what", required=True)
    e = sub.add_parser("env")
    e.add_argument("--envs", type=int, default=16)
    e.add_argument("--frames", type=int, default=6000)
    e.add_argument("--config")
    pub = sub.add_parser("publish")
    pub.add_argument("--dir", required=True)
    pub.add_argument("--envs", type=int, default=16)
    pub.add_argument("--frames", type=int, default=6000)
    pub.add_argument("--id", type=int, default=200)
    s = sub.add_parser("sample")
    s.add_argument("--dir", required=True)
    s.add_argument("--batch", type=int, default=32)
    s.add_argument("--crop-len", type=int, default=20)
    s.add_argument("--seconds", type=float, default=3.0)
    a = p.parse_args()
    if a.what == "env":
        out = env_figures(a.envs, a.frames, a.config)
    elif a.what == "publish":
        out = publish_figures(a.dir, a.envs, a.frames, a.id)
    else:
        out = sample_figures(a.dir, a.batch, a.crop_len, a.seconds)
    out["sacnav_python"] = sacnav.__file__
    print(json.dumps(out))


if __name__ == "__main__":
    main()
