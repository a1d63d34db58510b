"""The process choreography of the replay peers (`replay_peers.py`, `reverb_peer.py`): writer
processes that make their frames, wait for one start signal, write and report how many; then
a reader process. It imports neither PyTorch nor TensorFlow: each peer's environment has only
its own.

A writer target is called as `target(*args, ready, go, done)`: it makes its frames, calls
`ready.release()`, waits on `go`, writes, then puts the number of frames written on `done`.
A reader target is called as `target(*args, out)` and puts its one result on `out`.
"""

from __future__ import annotations

import queue
import time


def _results(q, procs, n: int, what: str) -> list:
    """`n` results from `q`, failing (instead of waiting forever) when a process died."""
    got = []
    while len(got) < n:
        try:
            got.append(q.get(timeout=1.0))
        except queue.Empty:
            for p in procs:
                if p.exitcode not in (None, 0):
                    raise SystemExit(f"{what} process {p.pid} exited with status {p.exitcode}")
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
            for p in procs:
                if p.exitcode not in (None, 0):
                    raise SystemExit(f"writer process {p.pid} exited with status {p.exitcode}")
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
