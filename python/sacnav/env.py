"""``NavEnv``: one sacnav environment as a ``gymnasium.Env`` (what ``gymnasium.make``
builds and ``gymnasium.utils.env_checker.check_env`` checks)."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import gymnasium
import numpy as np

from ._sacnav import NavCore
from .spaces import single_spaces

PathLike = Union[str, "os.PathLike[str]"]


class NavEnv(gymnasium.Env):
    """One environment: the same episodes, rewards and frames as a Rust collector with one
    environment (see :class:`sacnav.NavVectorEnv` for the arguments). ``reset(seed=s)``
    starts episode ``s`` of its stream; without a seed it goes on with the next episode.
    Observations are copies unless ``copy=False`` (then views valid until the next step).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(
        self,
        config: Optional[PathLike] = None,
        split: str = "train",
        collisions: Optional[str] = None,
        collector_id: int = 0,
        copy: bool = True,
        episodes_per_floor: int = 10,
        render_mode: Optional[str] = None,
        **_spec: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.core = NavCore(
            None if config is None else os.fspath(config),
            1,
            split,
            collisions,
            0,
            collector_id,
            episodes_per_floor,
        )
        self.render_mode = render_mode
        self.copy = copy
        self.observation_space, self.action_space = single_spaces(self.core)
        self._arrays = self.core.arrays()
        self._keys = list(self.observation_space.spaces)

    def _observation(self) -> dict[str, Any]:
        obs: dict[str, Any] = {}
        for k in self._keys:
            v = self._arrays[k][0]
            if k in ("goal", "bumped"):
                obs[k] = np.int64(v)
            else:
                obs[k] = v.copy() if self.copy else v
        return obs

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        (start,) = self.core.reset(seed)
        return self._observation(), start

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        action = np.asarray(action)
        if action.shape != (2,):
            raise ValueError(
                f"action must have shape (2,) (linear m/s, angular rad/s), got {action.shape}"
            )
        rewards, terminated, truncated, ends, _starts = self.core.step(action.reshape(1, 2))
        info: dict[str, Any] = ends[0][1] if ends else {}
        return self._observation(), float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self) -> Optional[np.ndarray]:
        rgb = self._arrays.get("rgb")
        return None if rgb is None else rgb[0].copy()

    def close(self) -> None:
        self.core.close()
