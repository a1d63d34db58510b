"""Stable-Baselines3's SAC (MultiInputPolicy, its defaults) trained on sacnav's env for a budget
of training minutes (the observation through nav_adapter.py: one uint8 image of 5 channels
for its NatureCNN, one vector; actions in [-1, 1]), each checkpoint scored on the held-out episodes with sacnav.evaluate (the
training clock stops meanwhile). A peer of `scripts/train.sh --config configs/easy.toml`.

    target/peer-env/bin/python tests/peer/sb3_sac.py --minutes 60 --dir runs/peer-sb3

Writes results.jsonl (one line per scored checkpoint: training minutes, environment steps,
updates, validation SR / SPL), final.json (the final and the best checkpoint on the test
split), run.json (the command and the settings), best.zip and final.zip (SB3's own files).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

import sacnav  # noqa: F401  (registers sacnav/Easy-v0 and sacnav/ObjectNav-v0)
from learning_clock import LearningClock, ResultsLog, score
from nav_adapter import AdaptedEnv

REPO = Path(__file__).resolve().parents[2]
warnings.filterwarnings("ignore", message="The given NumPy array is not writable")


class Sb3Policy:
    """An SB3 model as a sacnav.evaluate policy: its deterministic (mean) action."""

    def __init__(self, model: SAC, adapter) -> None:
        self.model, self.adapter = model, adapter

    def __call__(self, obs):
        action, _ = self.model.predict(self.adapter.obs(obs), deterministic=True)
        return self.adapter.action(action)


class ScoreEvery(BaseCallback):
    """Scores the model every `every` training minutes and stops it after `minutes`."""

    def __init__(self, a, log: ResultsLog, run_dir: Path, adapter) -> None:
        super().__init__()
        self.a, self.log, self.run_dir, self.adapter = a, log, run_dir, adapter
        self.clock = LearningClock()
        self.next = a.eval_every
        self.best = (-1.0, -1.0)

    def _on_step(self) -> bool:
        minutes = self.clock.minutes()
        done = minutes >= self.a.minutes
        if minutes >= self.next or done:
            self.next += self.a.eval_every
            with self.clock.pause():
                r = score(Sb3Policy(self.model, self.adapter), self.a.config, "validation")
                entry = {**r, "minutes": minutes, "env_steps": int(self.model.num_timesteps),
                         "updates": int(self.model._n_updates)}
                self.log.checkpoint(entry)
                if (r["sr"], r["spl"]) > self.best:
                    self.best = (r["sr"], r["spl"])
                    self.model.save(self.run_dir / "best.zip")
        return not done


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default=str(REPO / "configs/easy.toml"))
    p.add_argument("--minutes", type=float, default=60.0, help="training minutes (scoring not counted)")
    p.add_argument("--eval-every", type=float, default=6.0, help="training minutes between scored checkpoints")
    p.add_argument("--dir", default="runs/peer-sb3")
    p.add_argument("--envs", type=int, default=4, help="environments (SB3's DummyVecEnv)")
    p.add_argument("--buffer", type=int, default=50_000, help="replay buffer transitions")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    a.config = str(Path(a.config).resolve())
    run_dir = Path(a.dir)
    torch.manual_seed(a.seed)
    envs = DummyVecEnv([
        (lambda k=k: AdaptedEnv(gym.make("sacnav/Easy-v0", config=a.config,
                                         collector_id=a.seed * 1000 + k), np.uint8))
        for k in range(a.envs)
    ])
    envs.seed(a.seed)
    settings = {"envs": a.envs, "buffer_size": a.buffer, "minutes": a.minutes,
                "eval_every": a.eval_every, "seed": a.seed, "config": a.config,
                "torch_threads": torch.get_num_threads(), "sb3": "SAC MultiInputPolicy, defaults",
                "observation": "nav_adapter.py: uint8 image (5, 64, 64), vector (234,)"}
    log = ResultsLog(run_dir, "stable-baselines3 SAC", sys.argv, settings)
    model = SAC("MultiInputPolicy", envs, buffer_size=a.buffer, seed=a.seed, device="cpu", verbose=0)
    adapter = envs.envs[0].adapter
    cb = ScoreEvery(a, log, run_dir, adapter)
    model.learn(total_timesteps=10**9, callback=cb)
    model.save(run_dir / "final.zip")
    final = score(Sb3Policy(model, adapter), a.config, "test")
    best = score(Sb3Policy(SAC.load(run_dir / "best.zip", device="cpu"), adapter), a.config, "test")
    log.final({"minutes": cb.clock.minutes(), "env_steps": int(model.num_timesteps),
               "updates": int(model._n_updates), "final": final, "best": best,
               "best_validation": {"sr": cb.best[0], "spl": cb.best[1]}})
    envs.close()


if __name__ == "__main__":
    main()
