"""What the replay peers (`replay_peers.py`, `reverb_peer.py`) share: sacnav's frame layout,
their command-line arguments, and the process choreography: writer processes that make their
frames, wait for one start signal, write and report how many; then a reader process. It
imports neither PyTorch nor TensorFlow: each peer's environment has only its own.

A writer target is called as `target(*args, ready, go, done)`: it makes its frames, calls
`ready.release()`, waits on `go`, writes, then puts the number of frames written on `done`.
A reader target is called as `target(*args, out)` and puts its one result on `out`.
"""

from __future__ import annotations

import argparse
import queue
import time

# sacnav's default layout: 64 x 64 RGB, depth and goal mask, 222 LiDAR rays of 3 floats.
SIDE, RAYS = 64, 222
BODY_BYTES = SIDE * SIDE * 3 + SIDE * SIDE * 4 + SIDE * SIDE + RAYS * 3 * 4


def add_replay_args(p: argparse.ArgumentParser, capacity_help: str) -> None:
    """The arguments both peers take (sacnav-bench passes the same to each)."""
    p.add_argument("--capacity", type=int, default=30_000, help=capacity_help)
    p.add_argument("--frames", type=int, default=30_000)
    p.add_argument("--writers", type=int, default=1)
    p.add_argument("--frame-bytes", type=int, default=35_584)
    p.add_argument("--batch", type=int, default=32, help="crops per batch")
    p.add_argument("--crop-len", type=int, default=20)
    p.add_argument("--seconds", type=float, default=3.0, help="seconds of sampling")


def header_bytes(frame_bytes: int) -> int:
    """The bytes of a frame beyond its body's modalities (the header's), or exit."""
    if frame_bytes < BODY_BYTES:
        raise SystemExit(f"--frame-bytes {frame_bytes} is less than the body's {BODY_BYTES}")
    return frame_bytes - BODY_BYTES


def _fail_if_dead(procs, what: str) -> None:
    for p in procs:
        if p.exitcode not in (None, 0):
            raise SystemExit(f"{what} process {p.pid} exited with status {p.exitcode}")


def _results(q, procs, n: int, what: str) -> list:
    """`n` results from `q`, failing (instead of waiting forever) when a process died."""
    got = []
    while len(got) < n:
        try:
            got.append(q.get(timeout=1.0))
        except queue.Empty:
            _fail_if_dead(procs, what)
    return got


def timed_writers(ctx, target, writer_args: list[tuple]) -> tuple[int, float]:
    """Starts one writer process per entry of `writer_args` (multiprocessing context `ctx`),
    starts the clock once every writer is ready, and returns (frames written, seconds) when
    the last has reported."""
    ready, go, done = ctx.Semaphore(0), ctx.Event(), ctx.Queue()
    procs = [ctx.Process(target=target, args=(*args, ready, go, done)) for args in writer_args]
    for p in procs:
        p.start()
    for _ in procs:
        while not ready.acquire(timeout=1.0):
            _fail_if_dead(procs, "writer")
    start = time.perf_counter()
    go.set()
    written = sum(_results(done, procs, len(procs), "writer"))
    secs = time.perf_counter() - start
    for p in procs:
        p.join()
    return written, secs


def reader_result(ctx, target, args: tuple):
    """Runs `target(*args, out)` in a reader process and returns what it put on `out`."""
    out = ctx.Queue()
    r = ctx.Process(target=target, args=(*args, out))
    r.start()
    (result,) = _results(out, [r], 1, "reader")
    r.join()
    return result
