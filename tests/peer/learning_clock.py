"""What every learning peer on sacnav's env shares: a training clock that stops while a
checkpoint is scored, the scoring itself (sacnav.evaluate: the held-out episodes and the one
success rule of sacnav-eval), and the results file (results.jsonl, final.json) in the layout
`docs/peers/` keeps."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path
from typing import Any, Callable

import sacnav

# Checkpoints are scored on the validation split's 120 episodes, as `scripts/train.sh` scores
# the Rust learner's; the final and the best ones on the test split's 120.
EPISODES_PER_FLOOR = 10


class LearningClock:
    """Training time, not counting the time spent scoring checkpoints."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.paused = 0.0

    def minutes(self) -> float:
        return (time.perf_counter() - self.start - self.paused) / 60.0

    def pause(self) -> "_Pause":
        return _Pause(self)


class _Pause:
    def __init__(self, clock: LearningClock) -> None:
        self.clock = clock

    def __enter__(self) -> None:
        self.began = time.perf_counter()

    def __exit__(self, *_exc: Any) -> None:
        self.clock.paused += time.perf_counter() - self.began


def score(policy: Callable, config: str, split: str, num_envs: int = 8) -> dict[str, Any]:
    """`policy` (batched observations in, (N, 2) actions out) on `split`'s episodes."""
    began = time.perf_counter()
    r = sacnav.evaluate(policy, split=split, config=config, num_envs=num_envs,
                        episodes_per_floor=EPISODES_PER_FLOOR)
    return {"split": split, "episodes": len(r.episodes), "sr": r.success_rate, "spl": r.spl,
            "eval_seconds": time.perf_counter() - began}


class ResultsLog:
    """results.jsonl (one line per scored checkpoint) and final.json under `run_dir`."""

    def __init__(self, run_dir: Path, peer: str, command: list[str], settings: dict) -> None:
        self.run_dir = run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        self.path = run_dir / "results.jsonl"
        self.path.unlink(missing_ok=True)
        self.header = {"peer": peer, "command": command, "settings": settings,
                       "python": platform.python_version(), "machine": platform.machine()}
        (run_dir / "run.json").write_text(json.dumps(self.header, indent=2) + "\n")

    def checkpoint(self, entry: dict[str, Any]) -> None:
        with self.path.open("a") as f:
            f.write(json.dumps(entry) + "\n")
        print(json.dumps(entry), flush=True)

    def final(self, entry: dict[str, Any]) -> None:
        (self.run_dir / "final.json").write_text(json.dumps({**self.header, **entry}, indent=2) + "\n")
        print(json.dumps(entry), flush=True)
