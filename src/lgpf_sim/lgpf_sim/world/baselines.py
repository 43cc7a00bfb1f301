"""Classical team controllers to compare the learned policy with: ORCA, CAPT, greedy and two
decentralized ORCAs (local assignment; the nearest free goal).

All five drive the same MPE double integrator through velocity offsets u in [-1, 1]^2:
- ORCA (RVO2 through ``pyrvo``): each robot heads for its goal from an optimal assignment; ORCA's
  collision-free velocity is turned into the u that reaches it in one step (as far as |u| <= 1 lets).
- CAPT (Turpin et al. 2014): Hungarian assignment on squared distances, then every robot moves on a
  straight line with one common time profile, so all robots arrive together.
- Greedy: each robot to its nearest goal at the start, no coordination.
- Local ORCA (decentralized): each robot knows what the learned actor knows (its own state, the
  shared goal list, the k nearest robots it senses); every step it solves the assignment among itself
  and the robots it senses, heads for its own goal of that assignment and avoids with ORCA among the
  robots it senses. No central matching and no messages.
- Free-goal ORCA (decentralized): each robot reads the sensed/1 observation the learned actor reads
  (lgpf_sim.world.sensed_observation), heads for its nearest goal not known held and avoids with ORCA
  among the robots within its sensing radius. It is also the teacher of the imitation warm start of
  ``lgpf-train`` (lgpf_policy.imitation).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from .config import WorldConfig
from .controllers import Controller
from .dynamics import offset_for_velocity
from .observation_kinds import kind_of


def optimal_assignment(starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """goal index [K] for each robot minimising the sum of squared distances (-1: no goal left)."""
    rows, cols = linear_sum_assignment(cdist(starts, goals, "sqeuclidean"))
    assigned = np.full(len(starts), -1)
    assigned[rows] = cols
    return assigned


def arrival_velocity(pos, target, cfg: WorldConfig, braking_fraction: float = 0.6):
    """Velocity [K, 2] toward target that can still stop there: speed min(v_max, sqrt(2 a d), d / dt).

    a is braking_fraction of the largest deceleration |u| = 1 gives (velocity_gain / dt), leaving
    room for the damping-free part of the braking; v_max is the terminal speed of the dynamics.
    """
    delta = target - pos
    distance = np.linalg.norm(delta, axis=-1, keepdims=True)
    deceleration = braking_fraction * cfg.velocity_gain / cfg.dt
    speed = np.minimum.reduce([np.full_like(distance, cfg.terminal_speed),
                               np.sqrt(2 * deceleration * distance), distance / cfg.dt])
    return np.where(distance > 0, delta / np.maximum(distance, 1e-12) * speed, 0.0)


class GreedyController(Controller):
    """Each robot drives to the goal nearest to its start; robots neither coordinate nor avoid."""

    name = "greedy"

    def __init__(self, cfg: WorldConfig | None = None):
        self.cfg = cfg or WorldConfig()
        self.targets = None

    def reset(self, starts, goals):
        self.targets = np.asarray(goals)[cdist(starts, goals).argmin(axis=1)]

    def act(self, pos, vel, goals, obs):
        return offset_for_velocity(vel, arrival_velocity(pos, self.targets, self.cfg), self.cfg)


def synchronized_profile(max_axis_distance: float, cfg: WorldConfig, max_steps: int = 100_000):
    """Common progress beta[t] (0 -> 1, t = 0, 1, ...) of CAPT's straight-line moves.

    Every robot applies u_i = d_i w_t with d_i = goal_i - start_i, so by linearity it stays at
    start_i + d_i beta_t. |u_i| <= 1 bounds |w| by 1 / max_i |d_i|_inf. w is the largest value
    from which a full brake still stops by beta = 1 (time-optimal bang-bang, discretised).
    """
    a, b, dt = 1.0 - cfg.damping, cfg.velocity_gain, cfg.dt
    if max_axis_distance <= 0:
        return np.zeros(1)
    w_max = 1.0 / max_axis_distance

    def stopping_distance(speed):
        travelled = 0.0
        while speed > 1e-12:
            speed = max(a * speed - b * w_max, 0.0)
            travelled += speed * dt
        return travelled

    def reach(beta, speed, w):
        next_speed = a * speed + b * w
        return beta + next_speed * dt + stopping_distance(max(next_speed, 0.0)), next_speed

    beta, speed, profile = 0.0, 0.0, [0.0]
    for _ in range(max_steps):
        if 1.0 - beta < 1e-9 and speed < 1e-9:
            break
        low, high = -w_max, w_max
        if reach(beta, speed, high)[0] <= 1.0:
            w = high
        elif reach(beta, speed, low)[0] > 1.0:
            w = low
        else:
            for _ in range(50):
                mid = 0.5 * (low + high)
                low, high = (mid, high) if reach(beta, speed, mid)[0] <= 1.0 else (low, mid)
            w = low
        speed = a * speed + b * w
        beta = beta + speed * dt
        profile.append(beta)
    profile = np.asarray(profile)
    profile[-1] = 1.0 if abs(profile[-1] - 1.0) < 1e-6 else profile[-1]
    return profile


class CaptController(Controller):
    """CAPT: optimal assignment (squared distances), straight lines, synchronized arrival.

    With starts and goals each more than 2 sqrt(2) R apart, the straight lines keep every pair at
    least 2R apart at all times (Turpin et al. 2014, Thm. 1) when all robots start at rest.
    """

    name = "capt"

    def __init__(self, cfg: WorldConfig | None = None):
        self.cfg = cfg or WorldConfig()

    def reset(self, starts, goals):
        starts, goals = np.asarray(starts, dtype=np.float64), np.asarray(goals, dtype=np.float64)
        assigned = optimal_assignment(starts, goals)
        targets = np.where(assigned[:, None] >= 0, goals[np.maximum(assigned, 0)], starts)
        self.starts, self.displacement = starts, targets - starts
        self.profile = synchronized_profile(float(np.abs(self.displacement).max(initial=0.0)), self.cfg)
        self.t = 0

    def act(self, pos, vel, goals, obs):
        self.t += 1
        beta = self.profile[min(self.t, len(self.profile) - 1)]
        reference = self.starts + self.displacement * beta
        # deadbeat tracking: the u that lands on the reference next step; on the nominal path this
        # is exactly d_i w_t, and it pulls a perturbed robot back onto its line
        return offset_for_velocity(vel, (reference - pos) / self.cfg.dt, self.cfg)


def orca_velocities(sim, pos, vel, preferred) -> np.ndarray:
    """One step of an RVO2 simulator whose agents are the robots: their true positions and velocities
    and the preferred velocities in, ORCA's collision-free velocities [K, 2] out."""
    for i in range(len(pos)):
        sim.set_agent_position(i, (float(pos[i, 0]), float(pos[i, 1])))
        sim.set_agent_velocity(i, (float(vel[i, 0]), float(vel[i, 1])))
        sim.set_agent_pref_velocity(i, (float(preferred[i, 0]), float(preferred[i, 1])))
    sim.do_step()
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(pos))])


class OrcaController(Controller):
    """ORCA (RVO2 via pyrvo) toward optimally assigned goals, speed and radius matched to the world.

    Each step the RVO2 agents take the robots' true positions and velocities, the preferred velocity
    is arrival_velocity toward the assigned goal, and ORCA's new velocity becomes the u that reaches
    it in one step of the double integrator (clipped to [-1, 1]^2).
    """

    name = "orca"

    def __init__(self, cfg: WorldConfig | None = None, time_horizon: float = 1.0,
                 neighbor_distance: float | None = None, max_neighbors: int = 10,
                 radius_margin: float = 0.0):
        self.cfg = cfg or WorldConfig()
        self.time_horizon = time_horizon
        self.neighbor_distance = neighbor_distance or 2 * self.cfg.terminal_speed * time_horizon
        self.max_neighbors = max_neighbors
        self.radius = self.cfg.radius * (1.0 + radius_margin)

    def reset(self, starts, goals):
        import pyrvo

        starts, goals = np.asarray(starts, dtype=np.float64), np.asarray(goals, dtype=np.float64)
        assigned = optimal_assignment(starts, goals)
        self.targets = np.where(assigned[:, None] >= 0, goals[np.maximum(assigned, 0)], starts)
        self.sim = pyrvo.RVOSimulator(self.cfg.dt, self.neighbor_distance, self.max_neighbors,
                                      self.time_horizon, self.time_horizon, self.radius,
                                      self.cfg.terminal_speed)
        for p in starts:
            self.sim.add_agent((float(p[0]), float(p[1])))

    def act(self, pos, vel, goals, obs):
        preferred = arrival_velocity(pos, self.targets, self.cfg)
        return offset_for_velocity(vel, orca_velocities(self.sim, pos, vel, preferred), self.cfg)


def sensed_neighbours(pos: np.ndarray, k: int, sensing_radius: float) -> list[np.ndarray]:
    """For each robot, the indices of the (at most k) nearest other robots within sensing_radius,
    nearest first: the robots the learned actor's observation holds."""
    distance = cdist(pos, pos)
    np.fill_diagonal(distance, np.inf)
    order = np.argsort(distance, axis=1, kind="stable")[:, :k]
    return [row[distance[i, row] <= sensing_radius] for i, row in enumerate(order)]


def local_assignment(pos: np.ndarray, goals: np.ndarray, neighbours: list[np.ndarray]) -> np.ndarray:
    """Goal index [K] each robot picks from the optimal assignment (squared distances) among itself
    and its sensed neighbours over the whole goal list; robots far apart may pick the same goal until
    they sense each other. -1 where no goal is left for a robot (more robots than goals)."""
    cost = cdist(pos, goals, "sqeuclidean")
    chosen = np.full(len(pos), -1)
    for i, near in enumerate(neighbours):
        group = np.concatenate(([i], near))
        rows, cols = linear_sum_assignment(cost[group])
        mine = np.flatnonzero(rows == 0)
        if len(mine):
            chosen[i] = cols[mine[0]]
    return chosen


class LocalOrcaController(Controller):
    """Decentralized classical baseline: local assignment among sensed robots, then ORCA.

    A robot senses the k nearest robots within sensing_radius (k = the actor's k_nearest; radius
    infinite by default, as in the paper's observation). A neighbour's velocity is what two successive
    sensed frames give: in this world's integrator (p' = p + v' dt) that is its true velocity, so the
    RVO2 agents take the true velocities, and ORCA considers only the sensed robots (max_neighbors k,
    neighbour distance bounded by the sensing radius). radius_margin > 0 makes ORCA keep robots
    2 R (1 + radius_margin) apart, a clearance beyond contact (as OrcaController's).
    """

    name = "local_orca"

    def __init__(self, cfg: WorldConfig | None = None, time_horizon: float = 1.0,
                 sensing_radius: float = float("inf"), k: int | None = None, radius_margin: float = 0.0):
        self.cfg = cfg or WorldConfig()
        self.time_horizon = time_horizon
        self.sensing_radius = float(sensing_radius)
        self.k = self.cfg.k_nearest if k is None else int(k)
        self.neighbor_distance = min(2 * self.cfg.terminal_speed * time_horizon, self.sensing_radius)
        if not radius_margin >= 0:
            raise ValueError(f"radius_margin must be >= 0, got {radius_margin!r}")
        self.radius = self.cfg.radius * (1.0 + radius_margin)

    def reset(self, starts, goals):
        import pyrvo

        starts = np.asarray(starts, dtype=np.float64)
        self.sim = pyrvo.RVOSimulator(self.cfg.dt, self.neighbor_distance, max(self.k, 1),
                                      self.time_horizon, self.time_horizon, self.radius,
                                      self.cfg.terminal_speed)
        for p in starts:
            self.sim.add_agent((float(p[0]), float(p[1])))

    def act(self, pos, vel, goals, obs):
        goals = np.asarray(goals, dtype=np.float64)
        chosen = local_assignment(pos, goals, sensed_neighbours(pos, self.k, self.sensing_radius))
        targets = np.where(chosen[:, None] >= 0, goals[np.maximum(chosen, 0)], pos)
        preferred = arrival_velocity(pos, targets, self.cfg)
        return offset_for_velocity(vel, orca_velocities(self.sim, pos, vel, preferred), self.cfg)


class FreeGoalOrcaController(LocalOrcaController):
    """Decentralized classical baseline on exactly the sensed/1 observation: each robot heads for the
    nearest goal that no robot it senses holds (the observation's free-goal slot; a robot on a goal
    keeps it, since it does not sense itself) and avoids with ORCA among the robots it senses.
    sensing_radius defaults to cfg.sensing_radius, k to cfg.k_nearest. Two robots exactly as near to
    one goal can stall R from it, each keeping the other off (nothing breaks the tie).

    stall_margin (None: off): a robot that has stalled (sensed_observation.stalled: slow, off every goal,
    a free goal farther than R) counts as R (1 + stall_margin) wide in ORCA instead of R (1 + radius_margin),
    so behind seated neighbours it squeezes through the gap its clearance closed, at the speed the gap
    allows, instead of creeping with offsets of a few hundredths.

    stall_turn (degrees, None: off): a stalled robot's preferred velocity turns by this much (positive:
    counter-clockwise), so a robot held up behind a row of seated neighbours slides along it, round its end,
    instead of pressing straight at it.

    With cfg.observation 'sensed_memory' the robots remember the goals they saw held (sensed/3,
    observation.WorldObserver), as the actor reading that observation does; with 'sensed_claims' they also leave
    the goals nearer sensed robots claim (sensed/4: sensed_observation.claimed_goals), and so in a 'sensed_assigned'
    world, whose slot is the assignment's goal, not the nearest free one (that rule is lgpf_policy.assigned_orca);
    otherwise they know only what they sense now (sensed/1)."""

    name = "free_goal_orca"

    def __init__(self, cfg: WorldConfig | None = None, time_horizon: float = 1.0,
                 sensing_radius: float | None = None, k: int | None = None, radius_margin: float = 0.0,
                 stall_margin: float | None = None, stall_turn: float | None = None):
        cfg = cfg or WorldConfig()
        super().__init__(cfg, time_horizon, cfg.sensing_radius if sensing_radius is None else sensing_radius, k,
                         radius_margin)
        if stall_margin is not None and not stall_margin >= 0:
            raise ValueError(f"stall_margin must be >= 0 or None, got {stall_margin!r}")
        self.stall_radius = None if stall_margin is None else self.cfg.radius * (1.0 + stall_margin)
        if stall_turn is not None and not -180 <= stall_turn <= 180:
            raise ValueError(f"stall_turn must be an angle in degrees in [-180, 180] or None, got {stall_turn!r}")
        self.stall_turn = None if stall_turn is None else np.radians(stall_turn)
        from .observation import WorldObserver
        self.observer = WorldObserver(self.cfg.replace(observation=self._own_kind(self.cfg.observation),
                                                       sensing_radius=self.sensing_radius, k_nearest=self.k))

    @staticmethod
    def _own_kind(observation: str) -> str:
        """The observation this controller's robots make in a world of that kind: sensed/1, the remembering
        kinds as they are, sensed/4 for an assigning one (its free-goal slot is the nearest free goal)."""
        kind = kind_of(observation)
        if kind.assigns:
            return "sensed_claims"
        return observation if kind.remembers else "sensed"

    def reset(self, starts, goals):
        super().reset(starts, goals)
        self.observer.reset()

    def sensed(self, pos, vel, goals) -> np.ndarray:
        """The robots' sensed/1 (or sensed/3, sensed/4) observations [K, D] (lgpf_sim.world.sensed_observation)."""
        return self.observer.observe(pos, vel, goals)

    def reads(self, cfg) -> bool:
        """Whether the observations of a world configured by cfg hold this controller's own: a sensed one of its
        observer's world (radius, arena, sensing radius, k; sensed/2 starts with sensed/1) whose held goals and free
        goal are its own's (the same memory and claims; an assigning world's free goal is not). A caller whose
        observer is such a world's may pass them to act as `sensed` for a whole episode."""
        own, kind = self.observer.cfg, kind_of(cfg.observation)
        return (kind.sensed and not kind.assigns and cfg.replace(observation=own.observation) == own
                and self._own_kind(cfg.observation) == own.observation)

    def targets(self, pos, vel, goals, sensed=None) -> np.ndarray:
        """[K, 2]: each robot's nearest goal not known held, or its own position when every goal is."""
        from .sensed_observation import sensed_layout
        obs = self.sensed(pos, vel, goals) if sensed is None else sensed
        slots = sensed_layout(self.k)
        return np.where(obs[:, slots["free_exists"]] > 0.5, pos + obs[:, slots["free_rel"]], pos)

    def act(self, pos, vel, goals, obs, sensed=None):
        """Offsets [K, 2]; sensed: the robots' observations of this state when the caller has them (reads),
        else this controller observes it itself."""
        from .sensed_observation import stalled
        goals = np.asarray(goals, dtype=np.float64)
        sensed = self.sensed(pos, vel, goals) if sensed is None else sensed
        stuck = stalled(sensed, self.k, self.cfg.radius)
        if self.stall_radius is not None:
            for i, is_stuck in enumerate(stuck):
                self.sim.set_agent_radius(i, float(self.stall_radius if is_stuck else self.radius))
        preferred = arrival_velocity(pos, self.targets(pos, vel, goals, sensed), self.cfg)
        if self.stall_turn is not None and stuck.any():
            c, s = np.cos(self.stall_turn), np.sin(self.stall_turn)
            preferred[stuck] = preferred[stuck] @ np.array([[c, s], [-s, c]])
        return offset_for_velocity(vel, orca_velocities(self.sim, pos, vel, preferred), self.cfg)
