"""``evaluate``: any Python callable scored on a held-out split's fixed episodes, with the
one success rule and SPL of ``sacnav-eval``."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
Policy = Callable[[dict[str, np.ndarray]], Any]


@dataclass
class EvalResult:
    """Success rate and SPL over ``episodes`` (one dict per episode of the set, by index)."""

    split: str
    collisions: str
    success_rate: float
    spl: float
    episodes: list[dict[str, Any]] = field(repr=False)


def _item(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value


def evaluate(
    policy: Policy,
    split: str = "test",
    config: Optional[PathLike] = None,
    collisions: Optional[str] = None,
    num_envs: int = 4,
    episodes_per_floor: int = 10,
) -> EvalResult:
    """Runs ``policy`` once on every episode of ``split``'s set (``episodes_per_floor`` on each
    of its 12 floors: 120 by default, the episodes ``sacnav-eval`` runs) and scores it.

    ``policy(obs)`` gets the batched observations of a :class:`sacnav.NavVectorEnv` of
    ``num_envs`` environments and returns (num_envs, 2) actions. A policy with a method
    ``episode_started(k)`` is told when environment ``k`` begins an episode (to reset its
    memory)."""
    from .vector_env import NavVectorEnv

    env = NavVectorEnv(
        config=config,
        num_envs=num_envs,
        split=split,
        collisions=collisions,
        episodes_per_floor=episodes_per_floor,
    )
    try:
        total = env.core.episode_set_len
        if total == 0:
            raise ValueError(f"split {split!r} has no evaluation episodes; use validation or test")
        started = getattr(policy, "episode_started", None)
        obs, _ = env.reset()
        if started is not None:
            for k in range(num_envs):
                started(k)
        ended: list[int] = []
        results: dict[int, dict[str, Any]] = {}
        while len(results) < total:
            obs, _, _, _, info = env.step(policy(obs))
            if started is not None:
                # An environment whose episode ended at the last step started its next one
                # at this one (Gymnasium's next-step autoreset; its action was ignored).
                for k in ended:
                    started(k)
            ended = [int(k) for k in np.flatnonzero(info.get("_success", ()))]
            for k in ended:
                index = int(info["episode_index"][k])
                results.setdefault(
                    index, {key: _item(info[key][k]) for key in info if not key.startswith("_")}
                )
        episodes = [results[i] for i in sorted(results)]
        return EvalResult(
            split=split,
            collisions=env.core.collisions,
            success_rate=float(np.mean([e["success"] for e in episodes])),
            spl=float(np.mean([e["spl"] for e in episodes])),
            episodes=episodes,
        )
    finally:
        env.close()
