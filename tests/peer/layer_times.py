"""Times the `small` preset's layers one by one in PyTorch, at the shapes of one update
(B x T = 640 steps): forward alone, and forward with backward. The peer of
`cargo run --release --example layer_times` (learner/examples/layer_times.rs).

    python layer_times.py [--threads N]
"""

import argparse
import os
import time

import torch
from torch import nn
import torch.nn.functional as F

STEPS, REPEATS = 640, 10


def median_ms(f):
    f()
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        f()
        times.append((time.perf_counter() - t) * 1e3)
    return sorted(times)[REPEATS // 2]


def row(name, make):
    figures = []
    for backward in (False, True):
        net, x = make(backward)

        def once():
            with torch.enable_grad() if backward else torch.no_grad():
                y = net(x)
                if backward:
                    y.sum().backward()

        figures.append(median_ms(once))
    print(f"| {name} | {figures[0]:.2f} | {figures[1]:.2f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    torch.set_num_threads(ap.parse_args().threads)
    n = STEPS
    print(f"| layers ({n} steps, {torch.get_num_threads()} threads) | forward ms | forward + backward ms |")
    print("|---|---|---|")
    image = nn.Sequential(nn.Conv2d(5, 16, 3, 2), nn.ReLU(), nn.Conv2d(16, 32, 3, 1), nn.ReLU(), nn.Flatten(), nn.Linear(800, 128))
    row("image convolutions 5→16 (3/2), 16→32 (3/1), linear 800→128", lambda b: (image, torch.rand(n, 5, 16, 16)))
    lidar = nn.Sequential(
        nn.Conv1d(3, 8, 5, 3), nn.ReLU(), nn.Conv1d(8, 16, 3, 2), nn.ReLU(), nn.Conv1d(16, 16, 3, 2), nn.ReLU(),
        nn.Flatten(), nn.Linear(272, 128),
    )
    row("LiDAR convolutions 3→8 (5/3), 8→16 (3/2), 16→16 (3/2), linear 272→128", lambda b: (lidar, torch.rand(n, 3, 222)))
    mlp = nn.Sequential(nn.Linear(9, 128), nn.ReLU(), nn.Linear(128, 128))
    row("one embedding MLP 9→128→128", lambda b: (mlp, torch.rand(n, 9)))
    lstm = nn.LSTM(128, 128, batch_first=True)
    row("LSTM 128→128 over 32 crops of 20 steps", lambda b: (lambda x: lstm(x)[0], torch.rand(32, 20, 128, requires_grad=b)))
    head = nn.Sequential(nn.Linear(130, 128), nn.ReLU(), nn.Linear(128, 1))
    row("one critic head 130→128→1", lambda b: (head, torch.rand(n, 130, requires_grad=b)))


if __name__ == "__main__":
    main()
