"""The world model's parameters in one validated dataclass (DESIGN.md's world conventions)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .observation_kinds import KINDS, kind_of

OBSERVATIONS = tuple(KINDS)
"""The observation kinds' names (observation_kinds.KINDS, where each kind is defined)."""
SENSED_OBSERVATIONS = tuple(name for name, kind in KINDS.items() if kind.sensed)
"""The kinds built from what a robot senses within sensing_radius (ObservationKind.sensed)."""


def observation_kind(name: str) -> str:
    """The observation kind a kind or a spec names ('sensed' and 'sensed/1' -> 'sensed')."""
    return kind_of(name).name


ROBOTS = 10
"""K where nothing names it: the swarm of config/swarm.yaml, and every node's and tool's default."""


@dataclass(frozen=True)
class WorldConfig:
    """Parameters of the arena, the robots and the MPE double-integrator dynamics.

    All lengths are world units, times seconds. ``goal_spacing`` and ``start_spacing`` default to
    4.5 R and 2.1 R (the authors' Poisson-disc spacings) when left as ``None``.
    """

    half_width: float = 3.0
    """Half the side of the square arena centred on the origin."""
    radius: float = 0.15
    """Robot radius R; two robots collide when closer than 2R."""
    dt: float = 0.1
    """Integration step of the MPE dynamics."""
    damping: float = 0.25
    """MPE velocity damping per step: v <- v (1 - damping) + F / m dt."""
    mass: float = 1.0
    sensitivity: float = 5.0
    """Force per unit of velocity offset u (MPE's agent accel)."""
    k_nearest: int = 5
    """How many nearest goals and nearest other robots each observation holds."""
    observation: str = "paper"
    """Which observation the robots get, a kind of lgpf_sim.world.observation_kinds.KINDS: 'paper' (IV-D), or
    what a robot senses: 'sensed' (held goals, sensed robots, the nearest goal not known held),
    'sensed_velocities' (and the sensed robots' velocities), 'sensed_memory' (and the goals seen held
    remembered) or 'sensed_claims' (and the free goal skips goals nearer sensed robots claim)."""
    sensing_radius: float = 1.5
    """How far a robot senses other robots (world units); used by the sensed observations only."""
    episode_steps: int = 75
    contact_force: bool = False
    """Add MPE's soft contact force between overlapping robots."""
    contact_stiffness: float = 100.0
    """MPE's contact_force constant."""
    contact_margin: float = 1e-3
    """MPE's contact_margin (softness of the contact force)."""
    alpha: float = 1.0
    """Weight of the collision penalty r_c in r = r_p + alpha r_c (paper eq. 9)."""
    goal_spacing: float | None = None
    """Minimum distance between random training goals; None means 4.5 R."""
    start_spacing: float | None = None
    """Minimum distance between start positions; None means 2.1 R."""

    def __post_init__(self):
        positive = ["half_width", "radius", "dt", "mass", "sensitivity", "contact_stiffness",
                    "contact_margin"]
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"WorldConfig.{name} must be a positive finite number, got {value!r}")
        if not (0.0 < self.damping < 1.0):
            raise ValueError(f"WorldConfig.damping must lie in (0, 1) so velocities decay, got {self.damping!r}")
        for name in ("k_nearest", "episode_steps"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"WorldConfig.{name} must be an integer >= 1, got {value!r}")
        if self.observation not in KINDS:
            raise ValueError(f"WorldConfig.observation must be one of {', '.join(KINDS)}, got "
                             f"{self.observation!r}")
        if not (isinstance(self.sensing_radius, (int, float)) and self.sensing_radius > 0):
            raise ValueError(f"WorldConfig.sensing_radius must be a positive number, got {self.sensing_radius!r}")
        if not (isinstance(self.alpha, (int, float)) and math.isfinite(self.alpha) and self.alpha >= 0):
            raise ValueError(f"WorldConfig.alpha must be a finite number >= 0, got {self.alpha!r}")
        if self.radius * 2 >= self.half_width * 2:
            raise ValueError(f"WorldConfig.radius {self.radius} leaves no room in an arena of "
                             f"half-width {self.half_width}")
        # frozen dataclass: fill the radius-relative defaults through object.__setattr__
        if self.goal_spacing is None:
            object.__setattr__(self, "goal_spacing", 4.5 * self.radius)
        if self.start_spacing is None:
            object.__setattr__(self, "start_spacing", 2.1 * self.radius)
        for name in ("goal_spacing", "start_spacing"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"WorldConfig.{name} must be a positive finite number, got {value!r}")

    @property
    def terminal_speed(self) -> float:
        """Steady speed along one axis under |u| = 1: v = v (1 - d) + s dt / m  =>  v = s dt / (m d)."""
        return self.sensitivity * self.dt / (self.mass * self.damping)

    @property
    def velocity_gain(self) -> float:
        """Velocity change per step per unit of u: s dt / m."""
        return self.sensitivity * self.dt / self.mass

    @classmethod
    def from_mapping(cls, values: dict, source: str = "WorldConfig") -> "WorldConfig":
        """A config from a mapping (a YAML block, KEY=VALUE overrides); unknown keys are an error
        that names the known ones, not a TypeError from the constructor."""
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(f"unknown world option(s) {unknown} in {source}; known: {', '.join(known)}")
        return cls(**values)

    def for_robots(self, robots: int, density_robots: int) -> "WorldConfig":
        """This world for K robots: unchanged up to density_robots, beyond that an arena grown to the
        density this one has at density_robots (half-width times sqrt(K / density_robots))."""
        if robots <= density_robots:
            return self
        return self.replace(half_width=self.half_width * math.sqrt(robots / density_robots))

    def replace(self, **changes) -> "WorldConfig":
        """A copy with some fields changed (validated again).

        Spacings already resolved from the old radius stay; pass them again when changing radius.
        """
        return dataclasses.replace(self, **changes)


SHIPPED_OBSERVATIONS = ((1, 100, "sensed_assigned", 8.0), (101, None, "sensed_claims", 4.0))
"""The observation the shipped actor for K robots reads, as (lowest K, highest K or None, observation kind, sensing
radius): the default actor is chosen by K (lgpf_policy.checkpoint.default_checkpoint), and its observation with it.
imitation_assigned (sensed/5; imitation_assigned_small at K <= 6) forms K = 1-100 faster than imitation_claims
(sensed/4): at K = 100 on the 60 s shapes in 28 steps against 394, with fewer collisions (eval_split_k100.txt);
above K = 100 its 8 m neighbourhood and one assignment per robot cost more per step than the graph's real time
allows at K = 1000, so imitation_claims serves those (bench_assigned_k1000.txt). The assigning actors sense
8 m: in the deployed arena (6 m square) nearly every robot senses every other, so neighbours solve nearly the same
assignment and keep their goals, 1.1x the central optimum's time instead of 1.4-2.0x at 4 m (eval_sensing_8m.txt);
at 4 m two robots at the edge of each other's range switch goals as they come in and out of it. imitation_claims
senses 4 m: its observation costs O(K) per step at K = 1000, which an 8 m neighbourhood (4x the robots) would not."""
SHIPPED_FOR_ROBOTS = ""
"""The observation parameter's value that means: the one the shipped actor for `robots` reads (shipped_observation),
what config/swarm.yaml, every node, lgpf-up and the launch files default to."""
SHIPPED_SENSING = 0.0
"""The sensing_radius parameter's value that means: the shipped actor's for `robots` (shipped_observation), what
config/swarm.yaml and every node default to."""


def shipped_observation(robots: int = ROBOTS) -> dict:
    """The observation of the shipped actor for K robots: {"observation": kind, "sensing_radius": r}
    (SHIPPED_OBSERVATIONS). WorldConfig() itself keeps the paper's observation (IV-D): the training configs of the
    paper's actors and the RL interfaces (PettingZoo, Gymnasium) are built on it."""
    if not (isinstance(robots, int) and not isinstance(robots, bool) and robots >= 1):
        raise ValueError(f"robots must be an integer >= 1, got {robots!r}")
    kind, sensing = next((name, r) for low, high, name, r in SHIPPED_OBSERVATIONS
                         if low <= robots and (high is None or robots <= high))
    return {"observation": kind, "sensing_radius": sensing}


UNSHIPPED_SENSING_RADIUS = 4.0
"""The sensing radius of an observation kind that no shipped actor reads: the one every earlier sensed actor was
trained with."""


def shipped_sensing_radius(observation: str) -> float:
    """The sensing radius of the shipped actors that read `observation` (a kind or its spec; SHIPPED_OBSERVATIONS),
    UNSHIPPED_SENSING_RADIUS for a kind none reads."""
    kind = observation_kind(observation)
    return next((r for _, _, name, r in SHIPPED_OBSERVATIONS if name == kind), UNSHIPPED_SENSING_RADIUS)


def deployed_world(robots: int = ROBOTS) -> WorldConfig:
    """The world the nodes run for K robots by default: WorldConfig() with the shipped actor's observation for K."""
    return WorldConfig(**shipped_observation(robots))
