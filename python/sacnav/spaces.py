"""The observation and action spaces of one sacnav environment, from its core."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ._sacnav import LIDAR_RAYS, NavCore


def single_spaces(core: NavCore) -> tuple[spaces.Dict, spaces.Box]:
    """The observation ``Dict`` and action ``Box`` of one environment of ``core``."""
    width, height = core.image_size
    inf = np.float32(np.inf)
    obs: dict[str, spaces.Space] = {}
    modalities = set(core.modalities)
    if "rgb" in modalities:
        obs["rgb"] = spaces.Box(0, 255, (height, width, 3), np.uint8)
    if "depth" in modalities:
        obs["depth"] = spaces.Box(np.float32(0), inf, (height, width), np.float32)
    if "mask" in modalities:
        obs["mask"] = spaces.Box(0, 255, (height, width), np.uint8)
    if "lidar" in modalities:
        obs["lidar"] = spaces.Box(-inf, inf, (LIDAR_RAYS, 3), np.float32)
    low, high = core.action_bounds
    action = spaces.Box(np.array(low, np.float32), np.array(high, np.float32), (2,), np.float32)
    obs["goal"] = spaces.Discrete(9)
    obs["prev_action"] = spaces.Box(
        np.array(low, np.float32), np.array(high, np.float32), (2,), np.float32
    )
    obs["bumped"] = spaces.Discrete(2)
    return spaces.Dict(obs), action
