"""The `small` navigation network and its SAC update, written in PyTorch, timed on CPU.

The peer of `sacnav-learner bench --preset small`: the same layers and widths (378,534
trained parameters with every modality), the same batch of B crops of T steps, the same
losses (twin critics on the encoder's features, the actor on the features detached, a
learned temperature; one backward pass of the summed losses, three Adam steps, a Polyak
step of the target encoder and critic heads). Inputs are random tensors made once: the
time of an update does not depend on their values, and building them is not timed on
either side.

    python learner_peer.py [--batch 32] [--crop-len 20] [--updates 20] [--threads N]

Prints one JSON line: the median and mean milliseconds per update, the thread count and the
parameter count.
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

import torch
from torch import nn
import torch.nn.functional as F

LIDAR_RAYS = 222
GOAL_CLASSES = 9
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(sizes):
    """Linear layers with ReLU after every one but the last."""
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Encoder(nn.Module):
    """Per-modality embeddings summed, then an LSTM along each crop (zero initial state)."""

    def __init__(self, channels=5, side=16, embed=128, lstm=128):
        super().__init__()
        # Images: 16@3/2 -> 7x7, 32@3/1 -> 5x5, linear to the embedding.
        self.convs = nn.ModuleList([nn.Conv2d(channels, 16, 3, 2), nn.Conv2d(16, 32, 3, 1)])
        s = side
        for k, st in [(3, 2), (3, 1)]:
            s = (s - k) // st + 1
        self.image_fc = nn.Linear(32 * s * s, embed)
        # LiDAR: 8@5/3, 16@3/2, 16@3/2 over 222 rays of 3 channels, linear to the embedding.
        self.lidar_convs = nn.ModuleList(
            [nn.Conv1d(3, 8, 5, 3), nn.Conv1d(8, 16, 3, 2), nn.Conv1d(16, 16, 3, 2)]
        )
        n = LIDAR_RAYS
        for k, st in [(5, 3), (3, 2), (3, 2)]:
            n = (n - k) // st + 1
        self.lidar_fc = nn.Linear(16 * n, embed)
        self.prev_action = mlp([2, embed, embed])
        self.bump = mlp([1, embed, embed])
        self.goal = mlp([GOAL_CLASSES, embed, embed])
        self.lstm = nn.LSTM(embed, lstm, batch_first=True)
        self.features = lstm

    def forward(self, inp, batch, crop_len):
        x = inp["images"]
        for c in self.convs:
            x = F.relu(c(x))
        e = self.image_fc(x.flatten(1))
        y = inp["lidar"]
        for c in self.lidar_convs:
            y = F.relu(c(y))
        e = e + self.lidar_fc(y.flatten(1))
        e = e + self.prev_action(inp["prev_action"]) + self.bump(inp["bumped"]) + self.goal(inp["goal"])
        out, _ = self.lstm(e.view(batch, crop_len, -1))
        return out.reshape(batch * crop_len, self.features)


class Actor(nn.Module):
    """A tanh-squashed diagonal Gaussian with its log-std squashed into [-5, 2]."""

    def __init__(self, features, act, hidden=128):
        super().__init__()
        self.net = mlp([features, hidden, 2 * act])
        self.act = act

    def sample(self, obs, noise):
        out = self.net(obs)
        mean, raw = out[:, : self.act], out[:, self.act :]
        log_std = (torch.tanh(raw) + 1.0) * (0.5 * (LOG_STD_MAX - LOG_STD_MIN)) + LOG_STD_MIN
        u = mean + log_std.exp() * noise
        gaussian = (-0.5 * noise.square() - log_std - 0.5 * math.log(2 * math.pi)).sum(1, keepdim=True)
        squash = (2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))).sum(1, keepdim=True)
        return torch.tanh(u), gaussian - squash


class TwinCritic(nn.Module):
    def __init__(self, features, act, hidden=128):
        super().__init__()
        self.q1 = mlp([features + act, hidden, 1])
        self.q2 = mlp([features + act, hidden, 1])

    def forward(self, obs, act):
        x = torch.cat([obs, act], 1)
        return self.q1(x), self.q2(x)


class Critic(nn.Module):
    def __init__(self, act):
        super().__init__()
        self.enc = Encoder()
        self.heads = TwinCritic(self.enc.features, act)


def next_step(features, batch, crop_len):
    f = features.view(batch, crop_len, -1)
    return torch.cat([f[:, 1:], torch.zeros_like(f[:, :1])], 1).reshape(batch * crop_len, -1)


class Sac:
    def __init__(self, act=2, gamma=0.99, tau=0.005, lr=3.16e-4):
        self.critic = Critic(act)
        self.actor = Actor(self.critic.enc.features, act)
        self.target = Critic(act)
        self.target.load_state_dict(self.critic.state_dict())
        for p in self.target.parameters():
            p.requires_grad_(False)
        self.log_alpha = torch.zeros(1, requires_grad=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=lr)
        self.gamma, self.tau, self.act = gamma, tau, act
        self.target_entropy = -float(act)

    def num_params(self):
        return sum(p.numel() for p in self.critic.parameters()) + sum(
            p.numel() for p in self.actor.parameters()
        )

    def update(self, b):
        batch, crop_len = b["batch"], b["crop_len"]
        n = batch * crop_len
        ws = max(float(b["weight_sum"]), 1.0)
        w = b["weight"]
        alpha = self.log_alpha.exp().item()
        feats = self.critic.enc(b["input"], batch, crop_len)
        actor_feats = feats.detach()
        with torch.no_grad():
            target_feats = self.target.enc(b["input"], batch, crop_len)
            next_act, next_logp = self.actor.sample(next_step(actor_feats, batch, crop_len), torch.randn(n, self.act))
            t1, t2 = self.target.heads(next_step(target_feats, batch, crop_len), next_act)
            y = b["reward"] + b["not_done"] * self.gamma * (torch.minimum(t1, t2) - alpha * next_logp)
        q1, q2 = self.critic.heads(feats, b["act"])
        q_mean = ((q1 * w).sum() / ws).item()
        critic_loss = (((q1 - y).square() + (q2 - y).square()) * w).sum() / ws
        act, logp = self.actor.sample(actor_feats, torch.randn(n, self.act))
        heads = list(self.critic.heads.parameters())
        for p in heads:
            p.requires_grad_(False)
        p1, p2 = self.critic.heads(actor_feats, act)
        for p in heads:
            p.requires_grad_(True)
        actor_loss = ((alpha * logp - torch.minimum(p1, p2)) * w).sum() / ws
        logp = logp.detach()
        entropy = -((logp * w).sum() / ws).item()
        alpha_loss = -((self.log_alpha * (logp + self.target_entropy)) * w).sum() / ws
        stats = (critic_loss.item(), actor_loss.item(), alpha_loss.item(), q_mean, entropy)
        for opt in (self.critic_opt, self.actor_opt, self.alpha_opt):
            opt.zero_grad(set_to_none=True)
        (critic_loss + actor_loss + alpha_loss).backward()
        self.critic_opt.step()
        self.actor_opt.step()
        self.alpha_opt.step()
        with torch.no_grad():
            online = list(self.critic.parameters())
            target = list(self.target.parameters())
            torch._foreach_mul_(target, 1.0 - self.tau)
            torch._foreach_add_(target, online, alpha=self.tau)
        return stats


def random_batch(batch, crop_len, gen):
    n = batch * crop_len
    weight = torch.ones(n, 1)
    weight.view(batch, crop_len)[:, -1] = 0.0
    goal = torch.zeros(n, GOAL_CLASSES)
    goal[torch.arange(n), torch.randint(0, GOAL_CLASSES, (n,), generator=gen)] = 1.0
    return {
        "batch": batch,
        "crop_len": crop_len,
        "input": {
            "images": torch.rand(n, 5, 16, 16, generator=gen),
            "lidar": torch.rand(n, 3, LIDAR_RAYS, generator=gen),
            "prev_action": torch.rand(n, 2, generator=gen) * 2 - 1,
            "bumped": (torch.rand(n, 1, generator=gen) < 0.1).float(),
            "goal": goal,
        },
        "act": torch.rand(n, 2, generator=gen) * 2 - 1,
        "reward": torch.rand(n, 1, generator=gen) * 0.1,
        "not_done": torch.ones(n, 1),
        "weight": weight,
        "weight_sum": float(weight.sum()),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--crop-len", type=int, default=20)
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    if a.batch < 1 or a.crop_len < 2 or a.updates < 1 or a.threads < 1 or a.warmup < 0:
        sys.exit("learner_peer: --batch, --updates and --threads must be positive, --crop-len at least 2")
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    gen = torch.Generator().manual_seed(a.seed)
    sac = Sac()
    b = random_batch(a.batch, a.crop_len, gen)
    times = []
    stats = None
    for i in range(a.warmup + a.updates):
        t = time.perf_counter()
        stats = sac.update(b)
        if i >= a.warmup:
            times.append((time.perf_counter() - t) * 1e3)
    print(
        json.dumps(
            {
                "framework": "pytorch",
                "version": torch.__version__,
                "threads": torch.get_num_threads(),
                "parameters": sac.num_params(),
                "batch": a.batch,
                "crop_len": a.crop_len,
                "updates": a.updates,
                "ms_per_update": statistics.median(times),
                "ms_mean": statistics.fmean(times),
                "last_critic_loss": stats[0],
            }
        )
    )


if __name__ == "__main__":
    main()
