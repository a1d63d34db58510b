"""Reverb's side of the replay peers (`sacnav-bench --peers`): a Reverb server holding frames
with sacnav's modalities (RGB, depth, goal mask, LiDAR, the header's bytes), fed by writer
processes over gRPC (one item per crop position: the last 20 steps of an episode, as sacnav's
sampler draws from every crop position), and sampled as crops (B x T) by a reader process.
Prints one JSON object. It runs in an environment of its own (dm-reverb 0.14.0 needs
TensorFlow 2.15, which needs NumPy < 2):

    target/peer-reverb-env/bin/python tests/peer/reverb_peer.py --capacity 30000 --frames 30000 --writers 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import resource
import time

import numpy as np

from peer_processes import RAYS, SIDE, add_replay_args, header_bytes, reader_result, timed_writers

EPISODE = 50
TABLE = "crops"


def frames(n: int, header_bytes: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [{
        "rgb": rng.integers(0, 256, (SIDE, SIDE, 3), dtype=np.uint8),
        "depth": rng.random((SIDE, SIDE), dtype=np.float32),
        "mask": rng.integers(0, 2, (SIDE, SIDE), dtype=np.uint8),
        "lidar": rng.random((RAYS, 3), dtype=np.float32),
        "header": np.zeros((header_bytes,), np.uint8),
    } for _ in range(n)]


def writer(port: int, count: int, header_bytes: int, crop_len: int, seed: int, ready, go, done) -> None:
    import reverb
    client = reverb.Client(f"localhost:{port}")
    episode = frames(EPISODE, header_bytes, seed)
    ready.release()
    go.wait()
    written = 0
    with client.trajectory_writer(num_keep_alive_refs=crop_len) as w:
        while written < count:
            for step, frame in enumerate(episode):
                w.append(frame)
                if step + 1 >= crop_len:
                    w.create_item(TABLE, 1.0, {k: w.history[k][-crop_len:] for k in frame})
            w.end_episode()
            written += EPISODE
        w.flush()
    done.put(written)


def reader(port: int, batch: int, seconds: float, out) -> None:
    import reverb
    client = reverb.Client(f"localhost:{port}")
    crops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in client.sample(TABLE, num_samples=batch):
            crops += 1
    out.put((crops, time.perf_counter() - start, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_replay_args(p, "items (crop positions) held")
    a = p.parse_args()
    header = header_bytes(a.frame_bytes)
    import reverb
    server = reverb.Server(tables=[reverb.Table(
        name=TABLE, sampler=reverb.selectors.Uniform(), remover=reverb.selectors.Fifo(),
        max_size=a.capacity, rate_limiter=reverb.rate_limiters.MinSize(1))])
    ctx = mp.get_context("spawn")
    written, secs = timed_writers(
        ctx, writer, [(server.port, a.frames // a.writers, header, a.crop_len, w)
                      for w in range(a.writers)])
    crops, sample_secs, reader_rss = reader_result(ctx, reader, (server.port, a.batch, a.seconds))
    info = reverb.Client(f"localhost:{server.port}").server_info()[TABLE]
    print(json.dumps({
        "peer": "reverb", "writers": a.writers, "capacity": a.capacity, "frames": written,
        "frame_bytes": a.frame_bytes, "frames_per_s": written / secs,
        "gbps": written * a.frame_bytes / secs / 1e9, "items": int(info.current_size),
        "batch": a.batch, "crop_len": a.crop_len, "crops_per_s": crops / sample_secs,
        "server_max_rss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "reader_max_rss_kib": reader_rss,
    }))
    server.stop()


if __name__ == "__main__":
    main()
