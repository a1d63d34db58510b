"""sacnav from Python: the simulator as a Gymnasium vector env, a live pipeline's frames,
crops and weights as NumPy arrays over Rust memory.

>>> import numpy as np, sacnav
>>> env = sacnav.NavVectorEnv(config="easy", num_envs=2)
>>> obs, info = env.reset(seed=0)
>>> obs["rgb"].shape
(2, 64, 64, 3)
>>> obs, reward, terminated, truncated, info = env.step(np.zeros((2, 2), np.float32))
>>> env.close()

Gymnasium is needed for :class:`NavVectorEnv` and :class:`NavEnv` (``pip install
sacnav[gym]``); :class:`Replay`, :class:`FramePublisher` and the weights classes need only
NumPy.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any


def _runtime_dir() -> None:
    # Mesa's Vulkan driver prints "XDG_RUNTIME_DIR is invalid or not set" each time a process
    # opens it without a runtime directory of its own (as scripts/env.sh does for the
    # binaries): give this process a private one (0700) when it has none.
    current = os.environ.get("XDG_RUNTIME_DIR")
    if current and os.path.isdir(current) and os.stat(current).st_uid == os.getuid():
        return
    path = os.path.join(tempfile.gettempdir(), f"sacnav-runtime-{os.getuid()}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
    except OSError:
        return
    if os.stat(path).st_uid == os.getuid():
        os.environ["XDG_RUNTIME_DIR"] = path


_runtime_dir()

from ._sacnav import (  # noqa: E402
    FLAG_BUMPED,
    FLAG_COLLISION,
    FLAG_EPISODE_START,
    FLAG_SUCCESS,
    FLAG_TERMINAL,
    FLAG_TRUNCATED,
    GOAL_CLASSES,
    LIDAR_RAYS,
    ClosedError,
    CollectorIdInUseError,
    ConfigError,
    Crops,
    FramePublisher,
    LayoutMismatchError,
    NavCore,
    Replay,
    ReplayTimeoutError,
    SacnavError,
    StoreNotFoundError,
    WeightsPublisher,
    WeightsSubscriber,
    preset_toml,
)

__all__ = [
    "FLAG_BUMPED",
    "FLAG_COLLISION",
    "FLAG_EPISODE_START",
    "FLAG_SUCCESS",
    "FLAG_TERMINAL",
    "FLAG_TRUNCATED",
    "GOAL_CLASSES",
    "LIDAR_RAYS",
    "ClosedError",
    "CollectorIdInUseError",
    "ConfigError",
    "Crops",
    "EvalResult",
    "FramePublisher",
    "LayoutMismatchError",
    "NavCore",
    "NavEnv",
    "NavVectorEnv",
    "Replay",
    "ReplayTimeoutError",
    "SacnavError",
    "StoreNotFoundError",
    "WeightsPublisher",
    "WeightsSubscriber",
    "evaluate",
    "preset_toml",
]

_GYM_NAMES = {"NavVectorEnv": "vector_env", "NavEnv": "env"}


def __getattr__(name: str) -> Any:
    # The Gymnasium classes load on first use, so that the package imports without Gymnasium.
    if name in _GYM_NAMES:
        try:
            module = __import__(f"sacnav.{_GYM_NAMES[name]}", fromlist=[name])
        except ModuleNotFoundError as e:
            if e.name == "gymnasium":
                raise ImportError(
                    f"sacnav.{name} needs Gymnasium: pip install 'sacnav[gym]' "
                    "(or gymnasium>=1.0)"
                ) from e
            raise
        return getattr(module, name)
    if name in ("evaluate", "EvalResult"):
        from . import evaluation

        return getattr(evaluation, name)
    raise AttributeError(f"module 'sacnav' has no attribute {name!r}")


try:  # Registered when Gymnasium is installed: gymnasium.make("sacnav/Easy-v0").
    from .registration import register_envs as _register_envs

    _register_envs()
except ModuleNotFoundError:
    pass
