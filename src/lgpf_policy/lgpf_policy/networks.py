"""Actor and critic networks of LGPF (paper III-C, III-D, V-A): a shared MLP actor with
Gumbel-softmax exploration, the permutation-invariant GCN critic (PIC) and the MADDPG MLP critic."""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from .checkpoint import ACTOR_OUTPUTS

ACTION_DIM = 5  # idle, right, left, up, down (each in [0, 1])


class Actor(nn.Module):
    """Shared decentralized policy: observation z_i -> 128 -> 128 -> 5 logits (ReLU).

    The action is 5 values in [0, 1] (idle, right, left, up, down), u = (right - left, up - down).
    output 'softmax' (the paper's): a probability vector over the 5 moves, softmax(logits) when
    deterministic, softmax(logits + Gumbel noise) (temperature 1, as MADDPG/PIC) when exploring; its
    u lies in the diamond |u_x| + |u_y| <= 1. output 'sigmoid': each value on its own, sigmoid(logits)
    or sigmoid(logits + logistic noise) (the two-outcome Gumbel-softmax); its u fills the square
    [-1, 1]^2, so a diagonal move is as fast as the dynamics allow."""

    def __init__(self, obs_dim: int, hidden: int = 128, action_dim: int = ACTION_DIM, output: str = "softmax"):
        super().__init__()
        if output not in ACTOR_OUTPUTS:
            raise ValueError(f"actor output must be one of {ACTOR_OUTPUTS}, got {output!r}")
        self.obs_dim = obs_dim
        self.hidden = hidden
        self.action_dim = action_dim
        self.output = output
        self.l0 = nn.Linear(obs_dim, hidden)
        self.l1 = nn.Linear(hidden, hidden)
        self.l2 = nn.Linear(hidden, action_dim)
        # obs_scale multiplies the raw observation before l0; part of the checkpoint's spec.
        self.register_buffer("obs_scale", torch.ones(obs_dim))

    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        if obs.shape[-1] != self.obs_dim:
            raise ValueError(f"Actor expects observations with {self.obs_dim} values, got {obs.shape[-1]}")
        x = obs * self.obs_scale
        x = F.relu(self.l0(x))
        x = F.relu(self.l1(x))
        return self.l2(x)

    def forward(self, obs: torch.Tensor, explore: bool = False, temperature: float = 1.0, noise_scale: float = 1.0):
        """Returns (action values [..., 5], logits [..., 5]); explore: a relaxed sample, its noise times noise_scale."""
        logits = self.logits(obs)
        if self.output == "sigmoid":
            return gumbel_sigmoid(logits, temperature, noise_scale) if explore else torch.sigmoid(logits), logits
        return gumbel_softmax(logits, temperature, noise_scale) if explore else torch.softmax(logits, -1), logits


def gumbel_softmax(logits: torch.Tensor, temperature: float = 1.0, noise_scale: float = 1.0) -> torch.Tensor:
    """Relaxed one-hot sample softmax((logits + s g) / temperature), g ~ Gumbel(0, 1), s = noise_scale."""
    u = torch.rand_like(logits).clamp_(1e-10, 1.0 - 1e-7)
    g = -torch.log(-torch.log(u))
    return torch.softmax((logits + noise_scale * g) / temperature, dim=-1)


def gumbel_sigmoid(logits: torch.Tensor, temperature: float = 1.0, noise_scale: float = 1.0) -> torch.Tensor:
    """Relaxed Bernoulli sample sigmoid((logits + s l) / temperature) per value, l ~ Logistic(0, 1), s = noise_scale."""
    u = torch.rand_like(logits).clamp_(1e-7, 1.0 - 1e-7)
    return torch.sigmoid((logits + noise_scale * (torch.log(u) - torch.log1p(-u))) / temperature)


PIC_LAYERS = ("authors", "mean")


class PICCritic(nn.Module):
    """Permutation-invariant critic Q_PI(z, a) = f_v o f_pool o f_GCN^(2) o f_GCN^(1)([z, a]) (eq. 6).

    Each layer follows the authors' code: h' = (relu(A h W_g) + relu(h W_s)) / N with the fully
    connected adjacency A = (1 - I) / N (no self loops; W_s carries the node itself). A h W_g is
    computed as (sum_j h_j W_g - h_i W_g) / N, so a layer costs O(N), not O(N^2). Max pooling over
    robots, then a linear head. Works for any number of robots N.

    layers 'authors' divides each layer by N as above, so two layers scale the features by 1 / N^2: one
    critic across robot counts sees K = 10 at 9 times K = 30's scale. 'mean' leaves that division out (the
    neighbour messages are still averaged by A), the same scale at every N."""

    def __init__(self, obs_dim: int, hidden: int = 128, action_dim: int = ACTION_DIM, pool: str = "max",
                 layers: str = "authors"):
        super().__init__()
        if pool not in ("max", "mean"):
            raise ValueError(f"pool must be 'max' or 'mean', got {pool!r}")
        if layers not in PIC_LAYERS:
            raise ValueError(f"PIC layers must be one of {PIC_LAYERS}, got {layers!r}")
        self.pool, self.layers = pool, layers
        in_dim = obs_dim + action_dim
        self.gc1 = nn.Linear(in_dim, hidden, bias=False)   # W_g of layer 1 (neighbour messages)
        self.nn_gc1 = nn.Linear(in_dim, hidden)             # W_s of layer 1 (the node itself)
        self.gc2 = nn.Linear(hidden, hidden, bias=False)
        self.nn_gc2 = nn.Linear(hidden, hidden)
        self.v = nn.Linear(hidden, 1)                       # f_v
        with torch.no_grad():
            self.v.weight.mul_(0.1)
            self.v.bias.mul_(0.1)

    def _graph_layer(self, h: torch.Tensor, w_g: nn.Linear, w_s: nn.Linear) -> torch.Tensor:
        n = h.shape[-2]
        hg = w_g(h)
        neighbours = (hg.sum(dim=-2, keepdim=True) - hg) / n   # A h W_g, A = (1 - I) / N
        out = F.relu(neighbours) + F.relu(w_s(h))
        return out / n if self.layers == "authors" else out

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """obs [B, N, D], act [B, N, 5] -> Q [B]."""
        h = torch.cat([obs, act], dim=-1)
        h = self._graph_layer(h, self.gc1, self.nn_gc1)
        h = self._graph_layer(h, self.gc2, self.nn_gc2)
        pooled = h.max(dim=-2).values if self.pool == "max" else h.mean(dim=-2)
        # the head stays float32 under bf16 autocast: Q ~ -20 would be rounded to 1/8 in bfloat16
        with torch.autocast(device_type=pooled.device.type, enabled=False):
            return self.v(pooled.float()).squeeze(-1)


class MLPCritic(nn.Module):
    """MADDPG baseline critic: MLP over the concatenation of all robots' [z_i, a_i] (fixed N, ordered)."""

    def __init__(self, obs_dim: int, num_robots: int, hidden: int = 128, action_dim: int = ACTION_DIM):
        super().__init__()
        self.num_robots = num_robots
        self.l0 = nn.Linear(num_robots * (obs_dim + action_dim), hidden)
        self.l1 = nn.Linear(hidden, hidden)
        self.l2 = nn.Linear(hidden, 1)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        if obs.shape[-2] != self.num_robots:
            raise ValueError(f"this MADDPG critic was built for {self.num_robots} robots, got {obs.shape[-2]}")
        x = torch.cat([obs, act], dim=-1).flatten(-2)
        x = F.relu(self.l0(x))
        x = F.relu(self.l1(x))
        with torch.autocast(device_type=x.device.type, enabled=False):
            return self.l2(x.float()).squeeze(-1)


class TwinCritic(nn.Module):
    """Two critics of one kind (TD3's clipped double Q): called as a critic it is the first one's Q, which the actor
    follows; both() gives both, which the TD target takes the smaller of and the critic loss fits alike."""

    def __init__(self, first: nn.Module, second: nn.Module):
        super().__init__()
        self.first, self.second = first, second

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return self.first(obs, act)

    def both(self, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.first(obs, act), self.second(obs, act)


def critic_values(critic: nn.Module, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """(Q,) of a critic, (Q1, Q2) of twin critics: what the TD target takes the smallest of and the loss fits."""
    return critic.both(obs, act) if isinstance(critic, TwinCritic) else (critic(obs, act),)


def make_critic(kind: str, obs_dim: int, num_robots: int, hidden: int = 128, pic_layers: str = "authors",
                twin: bool = False, pic_pool: str = "max") -> nn.Module:
    if twin:
        return TwinCritic(*(make_critic(kind, obs_dim, num_robots, hidden, pic_layers, pic_pool=pic_pool)
                            for _ in range(2)))
    if kind == "pic":
        return PICCritic(obs_dim, hidden, pool=pic_pool, layers=pic_layers)
    if kind == "maddpg":
        return MLPCritic(obs_dim, num_robots, hidden)
    raise ValueError(f"unknown critic {kind!r}: use 'pic' or 'maddpg'")


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """phi_bar <- tau * phi + (1 - tau) * phi_bar (the delayed parameters of eq. 3)."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.lerp_(s, tau)


def actor_weights(actor: Actor) -> dict:
    """The actor's parameters as float32 numpy arrays, named as lgpf_policy.checkpoint expects."""
    return {k: v.detach().float().cpu().numpy() for k, v in actor.state_dict().items()}


def actor_from_weights(weights: dict, output: str = "softmax") -> Actor:
    """A torch Actor with the weights of a checkpoint (e.g. NumpyActor weights dict) and its output
    (the checkpoint's NumpyActor.output)."""
    import numpy as np
    w0 = np.asarray(weights["l0.weight"])
    actor = Actor(w0.shape[1], w0.shape[0], output=output)
    state = {k: torch.as_tensor(np.asarray(weights[k], dtype=np.float32)) for k in actor.state_dict()
             if k in weights}
    if "obs_scale" not in state:
        state["obs_scale"] = torch.ones(w0.shape[1])
    actor.load_state_dict(state)
    return actor
