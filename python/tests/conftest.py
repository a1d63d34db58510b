"""Fixtures of the package's tests: the Rust binaries, a small config, and a replay process
running in a temporary run directory."""

from __future__ import annotations

import gc
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterator, Optional

import pytest

REPO = Path(__file__).resolve().parents[2]

# Small homes and short episodes (the easy task's homes), a replay store of files in the run
# directory (nothing left in /dev/shm), room for 4 collectors.
TEST_TOML = """
[home]
rooms_min = 2
rooms_max = 3
area_min = 20.0
area_max = 40.0
[sim]
min_start_distance = 1.5
max_start_distance = 4.0
collect_steps = 30
eval_steps = 40
[replay]
storage = "dir"
capacity_mib = 64
max_collectors = 4
max_unroll = 100
"""


def bin_dir() -> Path:
    """Where the release binaries are: $SACNAV_BIN_DIR, else the cargo target dir."""
    if "SACNAV_BIN_DIR" in os.environ:
        return Path(os.environ["SACNAV_BIN_DIR"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release"


def binary(name: str) -> str:
    path = bin_dir() / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it first (cargo build --release --bins)")
    return str(path)


@pytest.fixture
def config_file(tmp_path: Path) -> Path:
    path = tmp_path / "test.toml"
    path.write_text(TEST_TOML)
    return path


class ReplayProcess:
    """A `sacnav-replay run` process of one run directory."""

    def __init__(self, run_dir: Path, config: Path) -> None:
        self.run_dir = run_dir
        self.config = config
        self.proc: Optional[subprocess.Popen] = None

    def start(self) -> "ReplayProcess":
        self.run_dir.mkdir(parents=True, exist_ok=True)
        log = open(self.run_dir / "replay-test.log", "ab")
        self.proc = subprocess.Popen(
            [binary("sacnav-replay"), "run", "--dir", str(self.run_dir), "--config", str(self.config)],
            stdout=log,
            stderr=log,
        )
        deadline = time.monotonic() + 60
        while not (self.run_dir / "replay-status.json").exists():
            if self.proc.poll() is not None:
                pytest.fail(f"sacnav-replay exited with {self.proc.returncode}: {self.log()}")
            if time.monotonic() > deadline:
                pytest.fail(f"sacnav-replay did not start in 60 s: {self.log()}")
            time.sleep(0.05)
        return self

    def log(self) -> str:
        return (self.run_dir / "replay-test.log").read_text(errors="replace")[-3000:]

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


def clean_run(run_dir: Path, keep_shards: bool = True) -> None:
    """Removes the run's iceoryx2 files (what its processes leave in /dev/shm) and, unless
    `keep_shards`, its store."""
    if run_dir.exists():
        subprocess.run(
            [binary("sacnav-replay"), "clean", "--dir", str(run_dir)]
            + (["--keep-shards"] if keep_shards else []),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            check=False,
        )


@pytest.fixture(autouse=True)
def clean_temp_runs(tmp_path: Path) -> Iterator:
    """Whatever a test ran in its temp dir (a replay, a publisher, the weights) leaves nothing
    in /dev/shm: once the test is over, the temp dir and each folder in it are cleaned as run
    directories, their stores included."""
    yield
    gc.collect()
    for run_dir in [tmp_path, *(p for p in tmp_path.iterdir() if p.is_dir())]:
        clean_run(run_dir, keep_shards=False)


@pytest.fixture
def replay_factory(tmp_path: Path, config_file: Path) -> Iterator:
    """Starts replays of run directories under the test's temp dir; stops them and cleans
    their shared memory at the end."""
    started: list[ReplayProcess] = []

    def make(name: str = "run") -> ReplayProcess:
        r = ReplayProcess(tmp_path / name, config_file).start()
        started.append(r)
        return r

    yield make
    for r in started:
        r.stop()
        clean_run(r.run_dir)


def wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


PYTHON = sys.executable
