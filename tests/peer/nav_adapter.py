"""sacnav's observations and actions in the shapes the learning peers' stock models take: one
image of 5 channels (RGB, depth / 10 m, the goal mask as 0 or 1; channels first) for their
convolutional encoders, and one vector (LiDAR ranges / 10 m, the goal one-hot, the previous
action scaled to [-1, 1], the bump bit) for their MLPs; actions in [-1, 1], scaled into the
robot's ranges. Without it, Stable-Baselines3 flattens the (64, 64) depth and mask into its
MLP (8,192 inputs a layer) and Sample Factory refuses the Discrete goal."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

RANGE_SCALE = 10.0


class Adapter:
    """The adapted spaces, and the conversions for one observation or a batch of them.

    `image_dtype` uint8 makes the image a Box(0, 255) (what SB3 treats as an image and scales
    by 1/255 itself), float32 a Box(0, 1)."""

    def __init__(self, space: gym.spaces.Dict, action_space: gym.spaces.Box,
                 image_dtype: type = np.float32) -> None:
        h, w = space["rgb"].shape[:2]
        self.classes = int(space["goal"].n)
        rays = space["lidar"].shape[0]
        self.low = action_space.low.astype(np.float32)
        self.high = action_space.high.astype(np.float32)
        self.image_dtype = np.dtype(image_dtype)
        self.image_max = 255.0 if self.image_dtype == np.uint8 else 1.0
        self.observation_space = gym.spaces.Dict({
            "obs": gym.spaces.Box(0, self.image_max, (5, h, w), self.image_dtype),
            "vec": gym.spaces.Box(-np.inf, np.inf, (rays + self.classes + 3,), np.float32),
        })
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def obs(self, o: dict) -> dict:
        """Works on one observation or a batch (leading dimensions kept)."""
        rgb = np.moveaxis(np.asarray(o["rgb"], np.float32) / 255.0, -1, -3)
        depth = np.clip(np.asarray(o["depth"], np.float32) / RANGE_SCALE, 0.0, 1.0)[..., None, :, :]
        mask = (np.asarray(o["mask"]) > 0).astype(np.float32)[..., None, :, :]
        image = np.concatenate([rgb, depth, mask], axis=-3) * self.image_max
        lidar = np.asarray(o["lidar"], np.float32)
        ranges = np.clip(np.linalg.norm(lidar[..., :2], axis=-1) / RANGE_SCALE, 0.0, 1.0)
        goal = np.eye(self.classes, dtype=np.float32)[np.asarray(o["goal"], np.int64)]
        prev = (np.asarray(o["prev_action"], np.float32) - self.low) / (self.high - self.low) * 2 - 1
        bumped = np.asarray(o["bumped"], np.float32)[..., None]
        return {"obs": image.astype(self.image_dtype),
                "vec": np.concatenate([ranges, goal, prev, bumped], axis=-1)}

    def action(self, a: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(a, np.float32), -1.0, 1.0)
        return self.low + (a + 1.0) * 0.5 * (self.high - self.low)


class AdaptedEnv(gym.Wrapper):
    """A sacnav env seen through an :class:`Adapter`."""

    def __init__(self, env: gym.Env, image_dtype: type = np.float32) -> None:
        super().__init__(env)
        self.adapter = Adapter(env.observation_space, env.action_space, image_dtype)
        self.observation_space = self.adapter.observation_space
        self.action_space = self.adapter.action_space

    def reset(self, **kw):
        o, info = self.env.reset(**kw)
        return self.adapter.obs(o), info

    def step(self, action):
        o, r, te, tr, info = self.env.step(self.adapter.action(action))
        return self.adapter.obs(o), r, te, tr, info
