"""Sample Factory's APPO (its defaults: GRU core, conv encoder) trained on sacnav's env for a
budget of seconds, then every checkpoint it saved scored on the held-out episodes with
sacnav.evaluate. A peer of `scripts/train.sh --config configs/easy.toml`.

    target/peer-sf-env/bin/python tests/peer/sf_appo.py train --minutes 60 --dir runs/peer-sf

Sample Factory 2.1.1 needs Gymnasium < 1.0 and NumPy < 2, so it runs in an environment of its
own (Gymnasium 0.29.1, NumPy 1.26.4; sacnav's wheel works with both). Its encoders take images
as (C, H, W) and vectors as 1-D, so the observation goes through nav_adapter.py (one image
of 5 channels, one vector; actions in [-1, 1]).

sacnav.evaluate needs Gymnasium 1.x, so the checkpoints are scored afterwards by `score` run
with --score-python (an environment with Gymnasium 1.x, PyTorch and sample-factory installed
without its dependencies: its model code runs there). Writes under --dir: Sample Factory's
own experiment folder (sf/), trained.json, results.jsonl (one line per
checkpoint: training minutes, environment steps, validation SR / SPL), final.json (the final
and the best checkpoint on the test split) and run.json.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import sacnav  # noqa: F401  (registers sacnav/Easy-v0)
from learning_clock import ResultsLog, score
from nav_adapter import Adapter, AdaptedEnv

REPO = Path(__file__).resolve().parents[2]
ENV_NAME = "sacnav_easy"


def make_env(full_env_name, cfg=None, env_config=None, render_mode=None):
    worker = 0 if env_config is None else int(env_config.worker_index)
    lane = 0 if env_config is None else int(env_config.vector_index)
    env = gym.make("sacnav/Easy-v0", config=cfg.sacnav_config, collector_id=worker * 100 + lane)
    return AdaptedEnv(env)


def sf_parser(argv: list[str]):
    from sample_factory.cfg.arguments import parse_full_cfg, parse_sf_args
    parser, _ = parse_sf_args(argv=argv)
    parser.add_argument("--sacnav_config", default=str(REPO / "configs/easy.toml"))
    return parse_full_cfg(parser, argv)


class SfPolicy:
    """A checkpoint of Sample Factory's actor-critic as a sacnav.evaluate policy: its mean
    action, with a GRU state per environment (zeroed when its episode starts)."""

    def __init__(self, cfg, checkpoint: Path, adapter: Adapter, num_envs: int) -> None:
        from sample_factory.model.actor_critic import create_actor_critic
        from sample_factory.model.model_utils import get_rnn_size
        self.model = create_actor_critic(cfg, adapter.observation_space, adapter.action_space)
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
        self.model.load_state_dict(state["model"])
        self.model.eval()
        self.adapter = adapter
        self.rnn = torch.zeros(num_envs, get_rnn_size(cfg))

    def episode_started(self, k: int) -> None:
        self.rnn[k] = 0.0

    def __call__(self, obs):
        from sample_factory.algo.utils.action_distributions import argmax_actions
        from sample_factory.algo.utils.rl_utils import prepare_and_normalize_obs
        o = {k: torch.from_numpy(v) for k, v in self.adapter.obs(obs).items()}
        with torch.no_grad():
            out = self.model(prepare_and_normalize_obs(self.model, o), self.rnn)
            self.rnn = out["new_rnn_states"]
            actions = argmax_actions(self.model.action_distribution())
        return self.adapter.action(actions.numpy())


def checkpoints(exp_dir: Path) -> list[tuple[int, Path]]:
    """(environment steps, path) of every checkpoint, oldest first."""
    found = []
    for p in (exp_dir / "checkpoint_p0").glob("checkpoint_*.pth"):
        m = re.match(r"checkpoint_(\d+)_(\d+)\.pth", p.name)
        if m:
            found.append((int(m.group(2)), p))
    return sorted(found)


def train(a) -> None:
    """Sample Factory's run, in its own environment (Gymnasium < 1.0)."""
    from sample_factory.algo.runners.runner import AlgoObserver
    from sample_factory.algo.utils.misc import ExperimentStatus
    from sample_factory.envs.env_utils import register_env
    from sample_factory.train import make_runner

    class Clock(AlgoObserver):
        """Sample Factory 2.1.1 never advances the runner's `total_train_seconds`, so its
        `--train_for_seconds` does not stop a run; this sets it after every training step."""

        def __init__(self) -> None:
            self.began = time.time()

        def on_training_step(self, runner, _iteration: int) -> None:
            runner.total_train_seconds = time.time() - self.began

    os.environ.setdefault("LP_NUM_THREADS", "1")
    run_dir = Path(a.dir).resolve()
    config = str(Path(a.config).resolve())
    register_env(ENV_NAME, make_env)
    sf_argv = [
        f"--env={ENV_NAME}", "--experiment=sf", f"--train_dir={run_dir}", "--device=cpu",
        f"--num_workers={a.workers}", f"--num_envs_per_worker={a.envs_per_worker}",
        f"--train_for_seconds={int(a.minutes * 60)}", f"--save_every_sec={int(a.eval_every * 60)}",
        "--keep_checkpoints=1000", "--with_wandb=False", f"--seed={a.seed}",
        f"--sacnav_config={config}",
    ]
    settings = {"sample_factory_args": sf_argv, "minutes": a.minutes, "config": config,
                "torch_threads": torch.get_num_threads(),
                "observation": "nav_adapter.py: float32 image (5, 64, 64), vector (234,)"}
    run_dir.mkdir(parents=True, exist_ok=True)
    cfg = sf_parser(sf_argv)
    began = time.time()
    cfg, runner = make_runner(cfg)
    runner.register_observer(Clock())
    status = runner.init()
    if status == ExperimentStatus.SUCCESS:
        status = runner.run()
    (run_dir / "trained.json").write_text(json.dumps(
        {"began_unix_s": began, "minutes": (time.time() - began) / 60.0, "sf_status": int(status),
         "command": sys.argv, "settings": settings}, indent=2) + "\n")
    if a.score_python:
        scored = subprocess.run([a.score_python, __file__, "score", "--dir", str(run_dir),
                                 "--config", config])
        if scored.returncode != 0:
            raise SystemExit(f"scoring the checkpoints failed ({scored.returncode})")


def score_checkpoints(a) -> None:
    """Every checkpoint of the run on the validation episodes, the final and the best on the
    test ones (in an environment with Gymnasium 1.x, which sacnav.evaluate needs)."""
    from sample_factory.utils.attr_dict import AttrDict
    run_dir = Path(a.dir).resolve()
    config = str(Path(a.config).resolve())
    trained = json.loads((run_dir / "trained.json").read_text())
    exp_dir = run_dir / "sf"
    cfg = AttrDict(json.loads((exp_dir / "config.json").read_text()))
    probe = gym.make("sacnav/Easy-v0", config=config)
    adapter = Adapter(probe.observation_space, probe.action_space)
    probe.close()
    found = checkpoints(exp_dir)
    if not found:
        raise SystemExit(f"Sample Factory (status {trained['sf_status']}) saved no checkpoint in {exp_dir}")
    log = ResultsLog(run_dir, "sample-factory APPO", trained["command"], trained["settings"])
    best = None
    for steps, path in found:
        r = score(SfPolicy(cfg, path, adapter, 8), config, "validation")
        entry = {**r, "minutes": (path.stat().st_mtime - trained["began_unix_s"]) / 60.0,
                 "env_steps": steps, "checkpoint": path.name}
        log.checkpoint(entry)
        if best is None or (r["sr"], r["spl"]) > (best[0]["sr"], best[0]["spl"]):
            best = (r, path)
    log.final({"minutes": trained["minutes"], "env_steps": found[-1][0],
               "sf_status": trained["sf_status"],
               "final": score(SfPolicy(cfg, found[-1][1], adapter, 8), config, "test"),
               "best": score(SfPolicy(cfg, best[1], adapter, 8), config, "test"),
               "best_checkpoint": best[1].name,
               "best_validation": {"sr": best[0]["sr"], "spl": best[0]["spl"]}})


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    t = sub.add_parser("train", help="train (Sample Factory's environment), then score")
    t.add_argument("--config", default=str(REPO / "configs/easy.toml"))
    t.add_argument("--minutes", type=float, default=60.0, help="training minutes")
    t.add_argument("--eval-every", type=float, default=6.0, help="minutes between checkpoints")
    t.add_argument("--dir", default="runs/peer-sf")
    t.add_argument("--workers", type=int, default=2, help="Sample Factory rollout workers")
    t.add_argument("--envs-per-worker", type=int, default=4)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--score-python", default=str(REPO / "target/peer-env/bin/python"),
                   help="an interpreter with Gymnasium 1.x, sacnav, torch and sample-factory "
                        "(installed --no-deps) that scores the checkpoints; empty: skip")
    s = sub.add_parser("score", help="score a trained run's checkpoints")
    s.add_argument("--dir", required=True)
    s.add_argument("--config", default=str(REPO / "configs/easy.toml"))
    a = p.parse_args()
    if a.what == "train":
        train(a)
    else:
        score_checkpoints(a)


if __name__ == "__main__":
    main()
