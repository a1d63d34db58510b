"""The paper's loop written in PyTorch on sacnav's transport: Python collectors acting with a
PyTorch actor, the Rust replay, and a PyTorch SAC learner that samples crops through
sacnav.Replay and publishes its actor through sacnav.WeightsPublisher; held-out evaluation
with sacnav.evaluate (the episodes and success rule of sacnav-eval).

    python python/examples/torch_sac.py --config configs/easy.toml --minutes 60 --dir runs/torch-sac

It needs the package (scripts/test.sh installs it into target/python-venv) and PyTorch, and
the Rust binaries (cargo build --release). What it wrote is in --dir: results.jsonl (one line
per held-out evaluation), actor-best.pt, actor-final.pt, final.json, and launch.log (the
replay's supervisor, `sacnav launch --external-collectors --collectors 0`).
"""

from __future__ import annotations

import argparse
import io
import json
import multiprocessing as mp
import os
import signal
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

import sacnav

REPO = Path(__file__).resolve().parents[2]
# The env's observations are read-only views of its buffers; the networks only read them.
warnings.filterwarnings("ignore", message="The given NumPy array is not writable")
NETWORK = "torch-sac-example"


class Encoder(nn.Module):
    """Images (RGB, depth, goal mask, pooled 4x) through two convolutions, LiDAR ranges, the
    goal one-hot, the previous action and the bump bit each through a layer, summed."""

    def __init__(self, width: int = 64, dim: int = 128) -> None:
        super().__init__()
        side = width // 4
        self.conv = nn.Sequential(
            nn.Conv2d(5, 16, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(), nn.Flatten(),
        )
        self.image = nn.Linear(32 * (side // 4) ** 2, dim)
        self.lidar = nn.Linear(sacnav.LIDAR_RAYS, dim)
        self.goal = nn.Embedding(len(sacnav.GOAL_CLASSES), dim)
        self.aux = nn.Linear(3, dim)
        self.dim = dim

    def forward(self, rgb, depth, mask, lidar, goal, prev_action, bumped):
        """rgb (N, H, W, 3) uint8, depth/mask (N, H, W), lidar (N, 222, 3), goal (N,),
        prev_action (N, 2) normalized, bumped (N,) -> (N, dim)."""
        x = torch.cat(
            [rgb.float().permute(0, 3, 1, 2) / 255.0,
             (depth.float().clamp(0, 10) / 10.0).unsqueeze(1),
             (mask.float() > 0).float().unsqueeze(1)], dim=1)
        x = F.avg_pool2d(x, 4)
        ranges = lidar[..., :2].float().norm(dim=-1).clamp(0, 10) / 10.0
        aux = torch.cat([prev_action.float(), bumped.float().unsqueeze(1)], dim=1)
        return F.relu(self.image(self.conv(x)) + self.lidar(ranges) + self.goal(goal.long())
                      + self.aux(aux))


def mlp(i: int, o: int) -> nn.Module:
    return nn.Sequential(nn.Linear(i, 256), nn.ReLU(), nn.Linear(256, o))


class Actor(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.enc = Encoder()
        self.head = mlp(self.enc.dim, 4)

    def forward(self, obs, deterministic: bool = False):
        """-> (action in [-1, 1] (N, 2), log-probability (N,))."""
        mu, log_std = self.head(self.enc(*obs)).chunk(2, dim=-1)
        log_std = log_std.clamp(-5, 2)
        u = mu if deterministic else mu + log_std.exp() * torch.randn_like(mu)
        a = torch.tanh(u)
        logp = (-0.5 * ((u - mu) / log_std.exp()) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(-1)
        logp = logp - (2 * (np.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return a, logp


class Critic(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.enc = Encoder()
        self.q1, self.q2 = mlp(self.enc.dim + 2, 1), mlp(self.enc.dim + 2, 1)

    def forward(self, obs, action):
        h = torch.cat([self.enc(*obs), action], dim=-1)
        return self.q1(h).squeeze(-1), self.q2(h).squeeze(-1)


class Bounds:
    """The affine map between the policy's [-1, 1] and the robot's action ranges."""

    def __init__(self, low, high) -> None:
        self.mid = (np.asarray(high) + np.asarray(low)) / 2
        self.half = (np.asarray(high) - np.asarray(low)) / 2

    def to_env(self, a: np.ndarray) -> np.ndarray:
        return (self.mid + self.half * a).astype(np.float32)

    def normalize(self, v):
        return (v - torch.as_tensor(self.mid, dtype=torch.float32)) / torch.as_tensor(
            self.half, dtype=torch.float32)


def env_obs(obs: dict, bounds: Bounds):
    prev = bounds.normalize(torch.from_numpy(np.asarray(obs["prev_action"])))
    return (torch.from_numpy(np.asarray(obs["rgb"])), torch.from_numpy(np.asarray(obs["depth"])),
            torch.from_numpy(np.asarray(obs["mask"])), torch.from_numpy(np.asarray(obs["lidar"])),
            torch.from_numpy(np.asarray(obs["goal"])), prev,
            torch.from_numpy(np.asarray(obs["bumped"])))


def collector(run_dir: str, config: str, first_id: int, envs: int, seed: int) -> None:
    """A Python collector: NavVectorEnv publishing into the replay, acting with the newest
    actor (uniform random actions until the first arrives)."""
    torch.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    pub = sacnav.FramePublisher(run_dir, collector_id=first_id, num_envs=envs, config=config)
    env = sacnav.NavVectorEnv(config=config, num_envs=envs, collector_id=first_id,
                              seed=seed, publisher=pub)
    weights = sacnav.WeightsSubscriber(run_dir, network=NETWORK)
    bounds = Bounds(env.single_action_space.low, env.single_action_space.high)
    actor, version = None, 0
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    while True:
        newest = weights.newest()
        if newest is not None:
            version, blob = newest
            actor = actor or Actor()
            actor.load_state_dict(torch.load(io.BytesIO(blob)))
        if actor is None:
            a = rng.uniform(-1, 1, size=(envs, 2))
        else:
            with torch.no_grad():
                a = actor(env_obs(obs, bounds))[0].numpy()
        obs, *_ = env.step(bounds.to_env(a))


class Policy:
    """The actor as a sacnav.evaluate policy: its mean action."""

    def __init__(self, actor: Actor, bounds: Bounds) -> None:
        self.actor, self.bounds = actor, bounds

    def __call__(self, obs):
        with torch.no_grad():
            return self.bounds.to_env(self.actor(env_obs(obs, self.bounds), True)[0].numpy())


def crop_obs(arrays: dict, bounds: Bounds):
    """The crops' observations as (B*T, ...) tensors: the images and LiDAR are views of the
    Crops' own buffers (no copy), the small header fields are converted."""
    def flat(a):
        t = torch.from_numpy(a)
        return t.reshape(-1, *t.shape[2:])
    bumped = (arrays["flags"].astype(np.int32) & sacnav.FLAG_BUMPED) != 0
    return (flat(arrays["rgb"]), flat(arrays["depth"]), flat(arrays["mask"]),
            flat(arrays["lidar"]), flat(arrays["goal"].astype(np.int64)),
            bounds.normalize(flat(arrays["prev_action"].copy())), flat(bumped))


def evaluate(actor, bounds, config, split, per_floor):
    actor.eval()
    r = sacnav.evaluate(Policy(actor, bounds), split=split, config=config, num_envs=8,
                        episodes_per_floor=per_floor)
    actor.train()
    return {"split": split, "episodes": len(r.episodes), "sr": r.success_rate, "spl": r.spl}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default=str(REPO / "configs/easy.toml"))
    p.add_argument("--minutes", type=float, default=60.0)
    p.add_argument("--dir", default="runs/torch-sac")
    p.add_argument("--collectors", type=int, default=1, help="collector processes")
    p.add_argument("--envs", type=int, default=8, help="environments per collector")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--crop-len", type=int, default=20)
    p.add_argument("--eval-every", type=float, default=10.0, help="minutes between evaluations")
    p.add_argument("--bin-dir", default=os.environ.get("SACNAV_BIN", str(REPO / "target/release")))
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    run_dir = Path(a.dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    config = str(Path(a.config).resolve())
    # The Rust replay, supervised by `sacnav launch` (restarted if it dies; on exit it commits
    # what it holds and the run's shared memory is removed); the collectors are this script's.
    (run_dir / "replay-status.json").unlink(missing_ok=True)  # an earlier run's
    launch_log = open(run_dir / "launch.log", "ab")
    launch = subprocess.Popen(
        [str(Path(a.bin_dir) / "sacnav"), "launch", "--external-collectors", "--collectors", "0",
         "--dir", str(run_dir), "--config", config],
        stdout=launch_log, stderr=subprocess.STDOUT)
    procs = []
    try:
        while not (run_dir / "replay-status.json").exists():
            if launch.poll() is not None:
                raise SystemExit(f"sacnav launch exited with {launch.returncode}; see {run_dir / 'launch.log'}")
            time.sleep(0.1)
        ctx = mp.get_context("spawn")
        for c in range(a.collectors):
            pr = ctx.Process(target=collector, args=(str(run_dir), config, c * a.envs, a.envs, a.seed + c),
                             daemon=True)
            pr.start()
            procs.append(pr)
        train(a, run_dir, config)
    finally:
        for pr in procs:
            pr.terminate()
        launch.send_signal(signal.SIGTERM)
        launch.wait(timeout=90)
        launch_log.close()


def train(a, run_dir: Path, config: str) -> None:
    probe = sacnav.NavVectorEnv(config=config, num_envs=1)
    bounds = Bounds(probe.single_action_space.low, probe.single_action_space.high)
    probe.close()
    actor, critic = Actor(), Critic()
    target = Critic()
    target.load_state_dict(critic.state_dict())
    log_alpha = torch.tensor(np.log(0.003), requires_grad=True)
    opt_actor = torch.optim.Adam(actor.parameters(), lr=3e-4)
    opt_critic = torch.optim.Adam(critic.parameters(), lr=3e-4)
    opt_alpha = torch.optim.Adam([log_alpha], lr=3e-4)
    weights = sacnav.WeightsPublisher(str(run_dir), network=NETWORK)
    replay = None
    while replay is None:
        try:
            replay = sacnav.Replay(str(run_dir), config=config, seed=a.seed)
            if replay.stats()["live_frames"] < 2000:
                replay = None
        except sacnav.StoreNotFoundError:
            pass
        if replay is None:
            time.sleep(1)
    start = time.monotonic()
    deadline = start + 60 * a.minutes
    next_eval = start + 60 * a.eval_every
    crops = replay.sample(a.batch, a.crop_len)
    arrays = crops.arrays()  # views: every sample(out=crops) refills them
    B, T = a.batch, a.crop_len
    updates, best = 0, -1.0
    results = open(run_dir / "results.jsonl", "a")
    while time.monotonic() < deadline:
        replay.sample(B, T, out=crops)
        obs = crop_obs(arrays, bounds)
        valid = torch.from_numpy(arrays["valid"]).bool()
        flags = torch.from_numpy(arrays["flags"].astype(np.int32))
        terminal = (flags & sacnav.FLAG_TERMINAL) != 0
        has_next = torch.zeros_like(valid)
        has_next[:, :-1] = valid[:, 1:]
        weight = (valid & (has_next | terminal)).float().reshape(-1)
        act = bounds.normalize(torch.from_numpy(arrays["action"])).reshape(-1, 2)
        reward = torch.from_numpy(arrays["reward"]).reshape(-1)
        not_done = (~terminal).float().reshape(-1)
        with torch.no_grad():
            a_next, logp_next = actor(obs)
            q1t, q2t = target(obs, a_next)
            v = torch.min(q1t, q2t) - log_alpha.exp() * logp_next
            v_next = torch.zeros_like(v).reshape(B, T)
            v_next[:, :-1] = v.reshape(B, T)[:, 1:]
            y = reward + 0.99 * not_done * v_next.reshape(-1)
        q1, q2 = critic(obs, act)
        n = weight.sum().clamp(min=1)
        critic_loss = ((((q1 - y) ** 2) + ((q2 - y) ** 2)) * weight).sum() / n
        opt_critic.zero_grad()
        critic_loss.backward()
        opt_critic.step()
        a_pi, logp = actor(obs)
        q1p, q2p = critic(obs, a_pi)
        actor_loss = ((log_alpha.exp().detach() * logp - torch.min(q1p, q2p)) * weight).sum() / n
        opt_actor.zero_grad()
        actor_loss.backward()
        opt_actor.step()
        alpha_loss = -(log_alpha * ((logp.detach() + -2.0) * weight)).sum() / n
        opt_alpha.zero_grad()
        alpha_loss.backward()
        opt_alpha.step()
        with torch.no_grad():
            for pt, pc in zip(target.parameters(), critic.parameters()):
                pt.mul_(0.995).add_(0.005 * pc)
        updates += 1
        if updates % 50 == 0:
            blob = io.BytesIO()
            torch.save(actor.state_dict(), blob)
            weights.publish(blob.getvalue(), updates)
        if time.monotonic() >= next_eval:
            next_eval += 60 * a.eval_every
            point = evaluate(actor, bounds, config, "validation", 5)
            point.update(updates=updates, minutes=(time.monotonic() - start) / 60,
                         inserted_frames=replay.stats()["inserted_frames"],
                         alpha=log_alpha.exp().item())
            results.write(json.dumps(point) + "\n")
            results.flush()
            print(json.dumps(point), flush=True)
            if point["sr"] > best:
                best = point["sr"]
                torch.save(actor.state_dict(), run_dir / "actor-best.pt")
    torch.save(actor.state_dict(), run_dir / "actor-final.pt")
    final = {"updates": updates, "minutes": (time.monotonic() - start) / 60,
             "inserted_frames": replay.stats()["inserted_frames"],
             "final": evaluate(actor, bounds, config, "test", 10)}
    if (run_dir / "actor-best.pt").exists():
        actor.load_state_dict(torch.load(run_dir / "actor-best.pt"))
        final["best"] = evaluate(actor, bounds, config, "test", 10)
    (run_dir / "final.json").write_text(json.dumps(final, indent=2))
    print(json.dumps(final), flush=True)


if __name__ == "__main__":
    main()
