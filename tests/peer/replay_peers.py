"""The replay peers' side of `sacnav-bench --peers`: TorchRL's ReplayBuffer over a
LazyMemmapStorage with a SliceSampler(slice_len=20), holding frames with sacnav's modalities
as arrays (RGB, depth, goal mask, LiDAR, and the header's bytes), written from writer
processes and sampled as crops (B x T) from a reader process. Prints one JSON object.

    target/peer-env/bin/python tests/peer/replay_peers.py torchrl --capacity 30000 --frames 30000 --writers 2 --dir /tmp/rb

The storage lives in --dir (a memory-mapped file per key). The buffer is made shared
(`shared=True`), the writers are processes forked from this one, each extending it an
episode of 50 frames at a time (its frames made before the clock starts); then a reader
process samples crops from it for --seconds.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.data import LazyMemmapStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SliceSampler

from peer_processes import RAYS, SIDE, add_replay_args, header_bytes, reader_result, timed_writers

# A writer's extend: one episode's worth of frames at a time.
CHUNK = 50
# Distinct episodes a writer makes before the clock starts (3,200 frames, 114 MB) and cycles
# through, each extend under a new episode id: 300 k frames made up front would take as much
# memory again as the storage.
POOL = 64


def frames(n: int, header_bytes: int, episode: int, first_step: int) -> TensorDict:
    """`n` frames of one episode: the modalities as arrays, the header as bytes, the episode
    id and the step (what SliceSampler cuts trajectories by)."""
    g = torch.Generator().manual_seed(episode)
    return TensorDict({
        "rgb": torch.randint(0, 256, (n, SIDE, SIDE, 3), dtype=torch.uint8, generator=g),
        "depth": torch.rand((n, SIDE, SIDE), generator=g),
        "mask": torch.randint(0, 2, (n, SIDE, SIDE), dtype=torch.uint8, generator=g),
        "lidar": torch.rand((n, RAYS, 3), generator=g),
        "header": torch.zeros((n, header_bytes), dtype=torch.uint8),
        "episode": torch.full((n,), episode, dtype=torch.int64),
        "step_count": torch.arange(first_step, first_step + n, dtype=torch.int64),
    }, batch_size=[n])


def make_buffer(capacity: int, directory: Path, crops: int, crop_len: int) -> ReplayBuffer:
    return ReplayBuffer(
        storage=LazyMemmapStorage(capacity, scratch_dir=str(directory), existsok=True),
        # cache_values: the trajectory boundaries are computed once (TorchRL's advice for
        # speed; valid here, where sampling starts after the writers are done).
        sampler=SliceSampler(slice_len=crop_len, traj_key="episode", cache_values=True),
        batch_size=crops * crop_len,
        shared=True,
    )


def writer(rb: ReplayBuffer, frames_to_write: int, header_bytes: int, first_episode: int,
           ready, go, done) -> None:
    """Extends `rb` with `frames_to_write` frames, CHUNK at a time, one episode a chunk."""
    count = max(1, frames_to_write // CHUNK)
    pool = [frames(CHUNK, header_bytes, first_episode + i, 0) for i in range(min(POOL, count))]
    episodes = [torch.full((CHUNK,), first_episode + i, dtype=torch.int64) for i in range(count)]
    ready.release()
    go.wait()
    for i in range(count):
        chunk = pool[i % len(pool)].clone(recurse=False)
        chunk["episode"] = episodes[i]
        rb.extend(chunk)
    done.put(count * CHUNK)


def rss_kib() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def disk_bytes(directory: Path) -> int:
    return sum(p.stat().st_blocks * 512 for p in directory.rglob("*") if p.is_file())


def reader(rb: ReplayBuffer, seconds: float, out) -> None:
    for _ in range(3):
        rb.sample()
    batches = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        rb.sample()
        batches += 1
    out.put((batches, time.perf_counter() - start, rss_kib()))


def torchrl_figures(a) -> dict:
    directory = Path(a.dir)
    directory.mkdir(parents=True, exist_ok=True)
    header = header_bytes(a.frame_bytes)
    rb = make_buffer(a.capacity, directory, a.batch, a.crop_len)
    rb.extend(frames(CHUNK, header, 10**9, 0))  # lays the storage out
    ctx = mp.get_context("fork")
    per_writer = a.frames // a.writers
    written, secs = timed_writers(
        ctx, writer, [(rb, per_writer, header, w * 10**6) for w in range(a.writers)])
    batches, sample_secs, reader_rss = reader_result(ctx, reader, (rb, a.seconds))
    return {"peer": "torchrl", "writers": a.writers, "capacity": a.capacity, "frames": written,
            "frame_bytes": a.frame_bytes, "frames_per_s": written / secs,
            "gbps": written * a.frame_bytes / secs / 1e9, "stored": len(rb),
            "batch": a.batch, "crop_len": a.crop_len, "crops_per_s": batches * a.batch / sample_secs,
            "ms_per_batch": sample_secs * 1e3 / max(1, batches),
            "storage_disk_bytes": disk_bytes(directory), "max_rss_kib": rss_kib(),
            "reader_max_rss_kib": reader_rss}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    s = sub.add_parser("torchrl", help="inserts from --writers processes, then crops from a reader")
    s.add_argument("--dir", required=True)
    add_replay_args(s, "frames held")
    a = p.parse_args()
    torch.set_num_threads(1)
    out = torchrl_figures(a)
    out["torch"] = torch.__version__
    out["pid"] = os.getpid()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
