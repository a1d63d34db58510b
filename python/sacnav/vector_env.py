"""``NavVectorEnv``: sacnav's simulator as a Gymnasium vector env."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._sacnav import FramePublisher, NavCore
from .spaces import single_spaces

PathLike = Union[str, "os.PathLike[str]"]



class NavVectorEnv(VectorEnv):
    """``num_envs`` sacnav environments stepped together, their camera views rendered in one
    pass (as a Rust collector with ``--envs num_envs`` does).

    Args:
        config: a preset (``"default"``, ``"easy"``, ``"paper"``) or the path of a TOML
            config file (``configs/*.toml``); ``None`` is ``"default"``.
        num_envs: environments, 1 to 64.
        split: ``"train"`` (training homes; environment ``k`` plays the episodes of Rust
            collector ``collector_id + k`` from episode ``seed`` on, bit for bit) or
            ``"validation"`` / ``"test"`` (the split's fixed evaluation episodes, as
            ``sacnav-eval`` runs them: environment ``k`` plays episodes ``k``, ``k + N``, ...).
        collisions: ``"stuck"`` or ``"slide"``, replacing the config's ``sim.collision``.
        seed: the first episode of every training environment's stream.
        collector_id: the collector id of environment 0.
        copy: return observations as arrays of the caller's own instead of views.
        publisher: a :class:`sacnav.FramePublisher` for these collector ids: every step is
            then published into the run's replay as a Rust collector's frame.
        episodes_per_floor: size of a held-out split's set (12 floors, default 10 each).

    Observations are a dict of ``rgb`` (N, H, W, 3) uint8, ``depth`` (N, H, W) float32
    (metres), ``mask`` (N, H, W) uint8 (goal pixels), ``lidar`` (N, 222, 3) float32
    (agent-frame hit points), ``goal`` (N,) int64 class, ``prev_action`` (N, 2) float32,
    ``bumped`` (N,) int64. Unless ``copy=True`` they are read-only NumPy views of the env's
    own buffers, valid until the next ``step`` or ``reset``, which write into them.

    Autoreset is Gymnasium's next-step mode: the step that ends an episode returns its last
    observation, with ``info`` keys ``success``, ``spl``, ``distance`` (geodesic metres left),
    ``collisions``, ``steps``, ``episode_return``, ``path_length``, ``shortest_path``,
    ``home``, ``floor``, ``goal``, ``episode_id`` and ``episode_index`` (each with its
    ``_key`` mask); the next step starts that environment's next episode, ignoring its
    action (reward 0, not terminated or truncated).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}

    def __init__(
        self,
        config: Optional[PathLike] = None,
        num_envs: int = 1,
        split: str = "train",
        collisions: Optional[str] = None,
        seed: int = 0,
        collector_id: int = 0,
        copy: bool = False,
        publisher: Optional[FramePublisher] = None,
        episodes_per_floor: int = 10,
        render_mode: Optional[str] = None,
        **_spec: Any,
    ) -> None:
        self.core = NavCore(
            None if config is None else os.fspath(config),
            num_envs,
            split,
            collisions,
            seed,
            collector_id,
            episodes_per_floor,
        )
        self.num_envs = num_envs
        self.copy = copy
        self.render_mode = render_mode
        self.single_observation_space, self.single_action_space = single_spaces(self.core)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._arrays: dict[str, np.ndarray] = self.core.arrays()
        self._obs_keys = list(self.single_observation_space.spaces)
        self.publisher: Optional[FramePublisher] = None
        if publisher is not None:
            self.attach(publisher)

    def attach(self, publisher: FramePublisher) -> None:
        """Publishes every later step into ``publisher``'s run (same collector ids and
        layout, or ``ValueError`` / ``LayoutMismatchError``)."""
        if list(publisher.collector_ids) != list(self.core.collector_ids):
            raise ValueError(
                f"the publisher's collector ids {publisher.collector_ids} are not this env's "
                f"{self.core.collector_ids}: give both the same collector_id and num_envs"
            )
        self.publisher = publisher

    def _observation(self) -> dict[str, np.ndarray]:
        obs = {k: self._arrays[k] for k in self._obs_keys}
        if self.copy:
            obs = {k: v.copy() for k, v in obs.items()}
        return obs

    def reset(
        self, *, seed: Optional[Union[int, list[int]]] = None, options: Optional[dict] = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Starts an episode in every environment; ``seed`` restarts the training streams at
        that episode (a list: its first entry). Returns (observations, infos)."""
        if isinstance(seed, (list, tuple)):
            seed = seed[0] if seed else None
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        starts = self.core.reset(None if seed is None else int(seed))
        infos: dict[str, Any] = {}
        for k, start in enumerate(starts):
            infos = self._add_info(infos, start, k)
        return self._observation(), infos

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every environment with its row of ``actions`` ((N, 2) float: linear m/s,
        angular rad/s). Returns (observations, rewards, terminations, truncations, infos)."""
        rewards, terminated, truncated, ends, starts = self.core.step(
            np.asarray(actions), self.publisher
        )
        infos: dict[str, Any] = {}
        for k, end in ends:
            infos = self._add_info(infos, end, k)
        return self._observation(), rewards, terminated, truncated, infos

    def render(self) -> Optional[np.ndarray]:
        """The RGB images of every environment, (N, H, W, 3), a copy."""
        rgb = self._arrays.get("rgb")
        return None if rgb is None else rgb.copy()

    def close_extras(self, **kwargs: Any) -> None:
        self.core.close()

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """Every array the core writes, ``pose`` (N, 3) included (views, read-only)."""
        return self._arrays

