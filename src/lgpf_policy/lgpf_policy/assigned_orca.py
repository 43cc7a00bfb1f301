"""Assigned-goal ORCA: a decentralized teacher whose robots agree on who goes where without messages.

Each robot, every step, solves the optimal assignment (squared distances, as CAPT's;
lgpf_sim.world.assignment.neighbourhood_assignment) of the goals to itself and every robot it senses (within the sensing radius, on a goal or not), and heads for its own goal of that
assignment, avoiding with ORCA among the robots it senses (free-goal ORCA's avoidance, stall options included).
What a robot uses, and nothing else:
- its own position;
- the positions of the robots within its sensing radius (the sensed observation's neighbourhood, not only its
  k nearest);
- the shared goal list, and what the sensed/3 memory gives (sensed_observation.remember_held): the goals it has
  seen held; a goal it remembers held whose holder it does not sense now is left out of its assignment, as
  taken by a robot it cannot see;
- its own choice of the step before: that goal's cost is multiplied by (1 - keep), so a robot does not dither
  between two goals of nearly equal cost.

Robots that sense the same robots compute the same assignment, so neighbours split the goals among themselves
consistently; a robot already on a goal takes part too, so it leaves that goal to a farther robot and moves to a
nearer empty one when that lowers the neighbourhood's sum of squared distances (the pairwise swaps of D-CAPT, made
implicit). The nearest-free-goal rule (FreeGoalOrcaController, sensed/4's free-goal slot) leaves the last goals far
from the robots that take them; this assignment leaves them near.
"""
from __future__ import annotations

import numpy as np
from lgpf_sim.world.assignment import neighbourhood_assignment
from lgpf_sim.world.baselines import FreeGoalOrcaController
from lgpf_sim.world.sensed_observation import remember_held
from scipy.spatial.distance import cdist

__all__ = ["AssignedGoalOrcaController", "AssignedSlotPolicy"]


class AssignedGoalOrcaController(FreeGoalOrcaController):
    """Free-goal ORCA with the goal of each robot from neighbourhood_assignment instead of the nearest free goal.

    Defaults are the teacher settings measured best (benchmarks/results/teacher_assignment_29.txt): ORCA keeps
    robots 2 R (1 + radius_margin) apart with radius_margin 0.3, time horizon 0.5 s, stalled robots turn by
    stall_turn -45 degrees with stall_margin 0, keep 0.2. The observer's memory (held goals) is its own sensed/3
    memory at the controller's sensing radius, whatever cfg.observation says."""

    name = "assigned_orca"

    def __init__(self, cfg=None, time_horizon: float = 0.5, sensing_radius: float | None = None,
                 k: int | None = None, radius_margin: float = 0.3, stall_margin: float | None = 0.0,
                 stall_turn: float | None = -45.0, keep: float = 0.2):
        super().__init__(cfg, time_horizon, sensing_radius, k, radius_margin, stall_margin, stall_turn)
        if not 0.0 <= keep < 1.0:
            raise ValueError(f"keep must be in [0, 1), got {keep!r}")
        self.keep = float(keep)
        self.memory = self.previous = None

    def reset(self, starts, goals):
        super().reset(starts, goals)
        self.memory = self.previous = None

    def targets(self, pos, vel, goals, sensed=None) -> np.ndarray:
        """[K, 2]: each robot's goal of its neighbourhood's assignment, or its own position when none is left."""
        goals = np.asarray(goals, dtype=np.float64)
        goal_dist = cdist(pos, goals)
        robot_dist = cdist(pos, pos)
        np.fill_diagonal(robot_dist, np.inf)
        if self.memory is not None and self.memory.shape != goal_dist.shape:
            self.memory = self.previous = None      # another goal list or team: forget
        self.memory = remember_held(self.memory, goal_dist, robot_dist, self.cfg.radius, self.sensing_radius)
        self.previous = neighbourhood_assignment(pos, goals, self.memory, self.cfg.radius, self.sensing_radius,
                                                 self.previous, self.keep)
        return np.where(self.previous[:, None] >= 0, goals[np.maximum(self.previous, 0)], pos)


class AssignedSlotPolicy:
    """A sensed/4 actor whose free-goal slot carries each robot's goal of neighbourhood_assignment instead of its
    nearest goal not known held or claimed: the observation it reads is sensed/4's (WorldObserver of cfg's
    sensed_claims world) with free_rel = that goal - own position and free_exists = whether one is left. Every
    robot computes its slot from what AssignedGoalOrcaController's robots use (own position, the robots within the
    sensing radius, the goals, its sensed/3 memory, its previous choice), so the team stays decentralized. The
    experiment that led to the sensed/5 observation (observation_kinds' sensed_assigned, which nodes compute and
    checkpoints declare); this rewrite keeps the actor's sensed/4 spec and serves lgpf-eval and the DAgger only."""

    def __init__(self, actor, cfg, keep: float = 0.2, name: str = "imitation_claims_assigned"):
        """actor: a NumpyActor, checkpoint path or shipped name reading sensed/4; None: no actor (rewrite only, in
        cfg's world, as the imitation's DAgger uses it)."""
        from lgpf_sim.world.observation import WorldObserver
        from lgpf_sim.world.observation_kinds import KINDS

        from .checkpoint import NumpyActor, load_actor
        kind = KINDS["sensed_claims"]
        self.actor = actor if actor is None or isinstance(actor, NumpyActor) else load_actor(actor)
        if self.actor is not None and self.actor.observation != kind.spec:
            raise ValueError(f"AssignedSlotPolicy rewrites a {kind.spec} observation; the actor reads "
                             f"{self.actor.observation}")
        radius = cfg.sensing_radius if self.actor is None else self.actor.spec["sensing_radius"]
        self.world = cfg.replace(observation=kind.name, sensing_radius=radius)
        if self.actor is not None:
            self.actor.check_compatible(self.world)
        self.observer = WorldObserver(self.world)
        self.assigner = AssignedGoalOrcaController(self.world, keep=keep)
        self.slots = kind.slots(self.world.k_nearest)
        self.name = name

    def reset(self, starts, goals) -> None:
        self.observer.reset()
        self.assigner.reset(starts, goals)

    def observe(self, pos, vel, goals) -> np.ndarray:
        """[K, D]: the sensed/4 observations with the assignment's goal in the free-goal slot."""
        return self.rewrite(self.observer.observe(pos, vel, goals), pos, vel, goals)

    def rewrite(self, obs, pos, vel, goals) -> np.ndarray:
        """A copy of sensed/4 observations obs [K, D] of this state with the assignment's goal in the free-goal
        slot (the assignment steps on: call once per step)."""
        obs = np.array(obs, copy=True)
        target = self.assigner.targets(pos, vel, goals)
        left = (self.assigner.previous >= 0)[:, None]
        obs[:, self.slots["free_rel"]] = (target - pos) * left
        obs[:, self.slots["free_exists"]] = left
        return obs

    def act(self, pos, vel, goals, obs) -> np.ndarray:
        return self.actor.offset(self.observe(pos, vel, np.asarray(goals, dtype=np.float64))).astype(np.float64)
