"""The observation kinds, one row each: every observation a world can give its robots, with its name
(WorldConfig.observation), the versioned spec actor checkpoints declare and observation messages carry, its
layout (the slots of one robot's observation, and the same in words), its flags and the family of shipped actors
that reads it.

lgpf_sim.world.config, lgpf_sim.world.observation (which computes them), lgpf_policy.checkpoint (its checks and
default actor), lgpf-eval and the policy node all read this table; a new kind is a new row here and its code in
observation.py or sensed_observation.py.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ObservationKind:
    """One observation kind. ``parts`` are the slots of one robot's observation in order, as
    (name, fixed size, size per nearest neighbour k)."""

    name: str
    """The kind as WorldConfig.observation names it."""
    spec: str
    """The versioned name actors declare (their checkpoint's spec "observation") and messages carry."""
    parts: tuple
    layout: str
    """The layout in words (saved in every actor checkpoint's spec as obs_layout)."""
    default_actor: str
    """The family of shipped actors (<family>_*.npz) a node takes for this kind when no checkpoint is named."""
    sensed: bool = False
    """Built from what a robot senses within sensing_radius (lgpf_sim.world.sensed_observation); positions are
    divided by the arena's half-width, so one actor serves arenas of any size."""
    velocities: bool = False
    """Carries the sensed robots' velocities relative to the robot's own."""
    remembers: bool = False
    """The robots remember the goals they saw held until they see them free (observation.WorldObserver)."""
    claims: bool = False
    """The nearest free goal skips the goals claimed by nearer sensed robots off their goals
    (sensed_observation.claimed_goals)."""
    assigns: bool = False
    """The free-goal slot is the robot's goal of the optimal assignment among itself and the robots it senses
    (lgpf_sim.world.assignment.neighbourhood_assignment, from its own memory and its choice of the step before)."""
    keep: float = 0.0
    """With assigns: the discount on the robot's previous choice (its cost times 1 - keep); part of the spec."""

    def slots(self, k: int) -> dict[str, slice]:
        """Where each part sits in one robot's observation for k nearest goals and robots."""
        out, start = {}, 0
        for name, fixed, per_k in self.parts:
            out[name] = slice(start, start + fixed + per_k * k)
            start = out[name].stop
        return out

    def dim(self, k: int) -> int:
        """Length D of one robot's observation for k nearest goals and robots."""
        return sum(fixed + per_k * k for _, fixed, per_k in self.parts)


_PAPER_PARTS = (("vel", 2, 0), ("pos", 2, 0), ("goal_rel", 0, 2), ("robot_rel", 0, 2))
_SENSED_PARTS = (("vel", 2, 0), ("pos", 2, 0), ("goal_rel", 0, 2), ("goal_held", 0, 1), ("robot_rel", 0, 2),
                 ("present", 0, 1), ("free_rel", 2, 0), ("free_exists", 1, 0))
_VELOCITY_PARTS = _SENSED_PARTS + (("robot_vel", 0, 2),)

_SENSED_WORDS = ("own vel (2), own pos / half_width (2), k nearest goals - own pos (2k), their held flags (k), "
                 "k nearest sensed robots - own pos (2k), their presence flags (k), nearest goal not known "
                 "held - own pos (2), its flag (1)")
_VELOCITY_WORDS = _SENSED_WORDS + ", k nearest sensed robots' velocity - own velocity (2k)"
_MEMORY_WORDS = _VELOCITY_WORDS + "; held = seen held and not seen free since (remembered)"
_CLAIMS_WORDS = _MEMORY_WORDS + ("; the nearest goal skips those claimed (a sensed robot off every goal nearer to "
                                 "it, for which it is the nearest goal not known held)")

ASSIGNED_KEEP = 0.5
"""sensed/5's keep (ObservationKind.keep): its previous choice's cost times 1 - keep."""
_ASSIGNED_WORDS = _MEMORY_WORDS + ("; the free-goal slot is instead the robot's goal of the optimal assignment (squared "
                                   "distances) of the goals not remembered held by a robot it does not sense to "
                                   f"itself and the robots it senses, its previous choice's cost times "
                                   f"{1 - ASSIGNED_KEEP:g}")

KINDS = {kind.name: kind for kind in (
    ObservationKind("paper", "paper/1", _PAPER_PARTS,
                    "own vel (2), own pos (2), k nearest goals - own pos (2k), k nearest robots - own pos (2k)",
                    default_actor="pic"),
    ObservationKind("sensed", "sensed/1", _SENSED_PARTS, _SENSED_WORDS, default_actor="pic", sensed=True),
    ObservationKind("sensed_velocities", "sensed/2", _VELOCITY_PARTS, _VELOCITY_WORDS, default_actor="imitation",
                    sensed=True, velocities=True),
    ObservationKind("sensed_memory", "sensed/3", _VELOCITY_PARTS, _MEMORY_WORDS, default_actor="imitation",
                    sensed=True, velocities=True, remembers=True),
    ObservationKind("sensed_claims", "sensed/4", _VELOCITY_PARTS, _CLAIMS_WORDS, default_actor="imitation",
                    sensed=True, velocities=True, remembers=True, claims=True),
    ObservationKind("sensed_assigned", "sensed/5", _VELOCITY_PARTS, _ASSIGNED_WORDS, default_actor="imitation",
                    sensed=True, velocities=True, remembers=True, assigns=True, keep=ASSIGNED_KEEP),
)}
"""Every observation kind by name: the paper's, then the sensed kinds, each adding to the one before (sensed/5:
sensed/3's, its free-goal slot from the neighbourhood assignment instead of sensed/4's claims)."""

SPECS = tuple(kind.spec for kind in KINDS.values())
"""Every kind's spec, in KINDS' order."""


def kind_of(name: str) -> ObservationKind:
    """The kind a name or a spec names ('sensed' and 'sensed/1' -> the sensed kind); ValueError naming the known
    ones otherwise."""
    for kind in KINDS.values():
        if name in (kind.name, kind.spec):
            return kind
    raise ValueError(f"unknown observation {name!r}; known: {', '.join(KINDS)} (specs {', '.join(SPECS)})")
