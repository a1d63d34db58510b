"""Type stubs of the extension module ``sacnav._sacnav`` (the Rust side of the package)."""

from os import PathLike
from typing import Any, Optional, Union

import numpy as np

_Path = Union[str, PathLike[str]]

FLAG_EPISODE_START: int
FLAG_TERMINAL: int
FLAG_TRUNCATED: int
FLAG_COLLISION: int
FLAG_SUCCESS: int
FLAG_BUMPED: int
GOAL_CLASSES: list[str]
LIDAR_RAYS: int

class SacnavError(Exception):
    """Base class of every error sacnav raises for what it cannot do."""

class ConfigError(SacnavError):
    """A config file that cannot be read, or a value out of range (the message names the field)."""

class StoreNotFoundError(SacnavError):
    """The run directory holds no replay store."""

class LayoutMismatchError(SacnavError):
    """The store or the run's replay uses another frame layout (both are named)."""

class CollectorIdInUseError(SacnavError):
    """Another live process publishes frames with this collector id."""

class ClosedError(SacnavError):
    """The object was closed."""

class ReplayTimeoutError(SacnavError):
    """No replay took a frame within the publisher's timeout."""

def preset_toml(name: str) -> str:
    """The TOML text of a built-in preset: "default", "easy" or "paper"."""

class NavCore:
    """The environments behind ``NavVectorEnv``, their observations in buffers of their own."""

    def __init__(
        self,
        config: Optional[str] = None,
        num_envs: int = 1,
        split: str = "train",
        collisions: Optional[str] = None,
        seed: int = 0,
        collector_id: int = 0,
        episodes_per_floor: int = 10,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def image_size(self) -> tuple[int, int]:
        """(width, height)."""
    @property
    def modalities(self) -> list[str]: ...
    @property
    def action_bounds(self) -> tuple[list[float], list[float]]:
        """(low, high) of (linear m/s, angular rad/s)."""
    @property
    def max_steps(self) -> int: ...
    @property
    def episode_set_len(self) -> int: ...
    @property
    def split(self) -> str: ...
    @property
    def collisions(self) -> str: ...
    @property
    def layout(self) -> str: ...
    @property
    def layout_hash(self) -> int: ...
    @property
    def config_toml(self) -> str: ...
    @property
    def collector_ids(self) -> list[int]: ...
    @property
    def closed(self) -> bool: ...
    def arrays(self) -> dict[str, np.ndarray]:
        """Read-only views of the observation buffers (rewritten by every reset and step)."""
    def reset(self, seed: Optional[int] = None) -> list[dict[str, Any]]: ...
    def step(
        self, actions: np.ndarray, publisher: Optional[FramePublisher] = None
    ) -> tuple[
        np.ndarray,
        np.ndarray,
        np.ndarray,
        list[tuple[int, dict[str, Any]]],
        list[tuple[int, dict[str, Any]]],
    ]:
        """(rewards, terminated, truncated, ends, starts) of one step of every environment."""
    def close(self) -> None: ...

class FramePublisher:
    """Publishes a NavVectorEnv's steps as collectors ``collector_id ..`` of a live run."""

    def __init__(
        self,
        run_dir: _Path,
        collector_id: int = 0,
        num_envs: int = 1,
        config: Optional[str] = None,
        timeout_s: float = 30.0,
    ) -> None: ...
    @property
    def collector_ids(self) -> list[int]: ...
    def stats(self) -> dict[str, int]:
        """frames, resends, reconnects."""
    def close(self) -> None: ...

class Crops:
    """B crops of T steps in buffers of their own."""

    @property
    def batch_size(self) -> int: ...
    @property
    def crop_len(self) -> int: ...
    def arrays(self) -> dict[str, np.ndarray]:
        """Views (no copy) of the modalities, ``valid`` and the header fields, each (B, T, ...)."""
    def info(self) -> list[dict[str, Any]]: ...
    def check(self) -> list[str]:
        """The store's checks of every valid step and the crops' continuity: problems found."""
    def frame_bytes(self, b: int, t: int) -> tuple[bytes, bytes]:
        """Step t of crop b as stored: (128 header bytes, body)."""

class Replay:
    """A run's replay store, mapped read-only."""

    def __init__(self, run_dir: _Path, config: Optional[str] = None, seed: int = 0) -> None: ...
    @property
    def layout(self) -> str: ...
    @property
    def layout_hash(self) -> int: ...
    def sample(self, batch: int, crop_len: int, out: Optional[Crops] = None) -> Crops:
        """Uniform random crops copied once from the shards into ``out`` (or a new Crops)."""
    def stats(self) -> dict[str, int]: ...
    def unrolls(self) -> list[dict[str, int]]: ...
    def read_unroll(self, seq: int) -> Optional[Crops]: ...

class WeightsPublisher:
    """Publishes any bytes, versioned and checksummed, to the run's collectors."""

    def __init__(self, run_dir: _Path, network: str = "torch") -> None: ...
    def publish(self, data: Union[bytes, bytearray], version: int) -> int: ...
    def serve_late_subscribers(self) -> None: ...
    def close(self) -> None: ...

class WeightsSubscriber:
    """Receives the newest intact blob of its network."""

    def __init__(self, run_dir: _Path, network: str = "torch") -> None: ...
    def newest(self) -> Optional[tuple[int, bytes]]: ...
    @property
    def refused(self) -> int: ...
    def close(self) -> None: ...
