"""The learned policy as an lgpf_sim Controller: every robot runs the shared actor on its own
observation (decentralized; positions and goals beyond the observation are not used)."""
from __future__ import annotations

import numpy as np
from lgpf_sim.world.controllers import Controller
from lgpf_sim.world.observation import WorldObserver
from lgpf_sim.world.observation_kinds import kind_of

from .checkpoint import NumpyActor, load_actor


class PolicyController(Controller):
    """Velocity offsets u [K, 2] from a NumpyActor (or a checkpoint path / shipped name).

    With cfg (a WorldConfig), the checkpoint is checked against it (CheckpointMismatch) and the robots
    get the observation the actor reads (whatever cfg.observation says), computed from the positions, so actors
    of every kind can be compared on the same episodes. With sample_seed, robots act with the Gumbel-softmax
    samples of training instead of the deterministic softmax (one generator seeded once, so a fixed sequence of
    episodes is reproducible)."""

    def __init__(self, actor: NumpyActor | str, cfg=None, name: str | None = None,
                 sample_seed: int | None = None):
        self.actor = actor if isinstance(actor, NumpyActor) else load_actor(actor)
        self.rng = None if sample_seed is None else np.random.default_rng(sample_seed)
        self.world = None
        if cfg is not None:
            kind = kind_of(self.actor.observation)
            self.world = cfg.replace(observation=kind.name, sensing_radius=self.actor.spec["sensing_radius"]
                                     if kind.sensed else cfg.sensing_radius)
            self.actor.check_compatible(self.world)
            self.observer = WorldObserver(self.world)
            # the episode's own observation is the actor's when its world computes the same one
            self.own_observation = self.world != cfg
        self.name = name or self.actor.spec.get("name") or "policy"

    def reset(self, starts, goals) -> None:
        if self.world is not None and self.own_observation:
            self.observer.reset()

    def act(self, pos, vel, goals, obs) -> np.ndarray:
        if self.world is not None and self.own_observation:   # the observation the actor reads
            obs = self.observer.observe(pos, vel, goals)
        return self.actor.offset(obs, self.rng).astype(np.float64)
