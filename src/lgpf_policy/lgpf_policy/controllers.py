"""The learned policy as an lgpf_sim Controller: every robot runs the shared actor on its own
observation (decentralized; positions and goals beyond the observation are not used)."""
from __future__ import annotations

import numpy as np
from lgpf_sim.world.controllers import Controller

from .checkpoint import NumpyActor, load_actor


class PolicyController(Controller):
    """Velocity offsets u [K, 2] from a NumpyActor (or a checkpoint path / shipped name).

    With cfg (a WorldConfig), the checkpoint is checked against it (CheckpointMismatch). With
    sample_seed, robots act with the Gumbel-softmax samples of training instead of the deterministic
    softmax (one generator seeded once, so a fixed sequence of episodes is reproducible)."""

    def __init__(self, actor: NumpyActor | str, cfg=None, name: str | None = None,
                 sample_seed: int | None = None):
        self.actor = actor if isinstance(actor, NumpyActor) else load_actor(actor)
        self.rng = None if sample_seed is None else np.random.default_rng(sample_seed)
        if cfg is not None:
            self.actor.check_compatible(cfg)
        self.name = name or self.actor.spec.get("name") or "policy"

    def act(self, pos, vel, goals, obs) -> np.ndarray:
        return self.actor.offset(obs, self.rng).astype(np.float64)
