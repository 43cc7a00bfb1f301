"""A safety shield between the policy and the robots: the smallest change to each robot's velocity
offset u in [-1, 1]^2 that keeps every pair of robots at least 2R apart under the MPE double
integrator (a discrete-time control-barrier-function QP per robot, solved with OSQP).

The barrier. For a pair (i, j): p = p_i - p_j, distance d, unit normal n = p / d, closing speed
c = -n . (v_i - v_j), gap s = d - 2R - margin. One MPE step (a = 1 - damping, g = sensitivity dt /
mass) gives the closing speed c+ = a c - g n . (u_i - u_j) and the distance d+ >= n . p+ = d - dt c+.
If from then on both robots coast (u = 0), damping alone shrinks every relative velocity by a per
step and the pair closes by at most dt c+ (1 + a + a^2 + ...) = dt c+ / (1 - a) in all. So the pair
is safe for ever when c+ <= (1 - a) s / dt, a half-plane in u (exact for the dynamics, not a
linearisation):

    g n . (u_i - u_j) >= a c - (1 - a) s / dt =: g b.

Coasting is one action that serves every pair at once: if all half-planes held at the last step,
u = 0 for every robot satisfies all of this step's (s+ >= a s and a c+ <= (1 - a) s+ / dt), so the
set is forward invariant and each robot's QP is feasible whatever its neighbours -- crowds, rings
and head-on pairs included -- as long as the robots started in it. Reciprocal split
(decentralizable): robot i takes n . u_i >= b / 2 and j takes -n . u_j >= b / 2; against a robot
that does not cooperate (holds still: no fresh command) the other takes all of b. Starts inside the
set's boundary (robots already closer than 2R + margin, or closing fast) can make a QP infeasible: a
slack with an exact penalty then keeps it solvable with the least violation (counted in ``stats``).

The arena wall is one more obstacle that never moves: the simulator clips robot centres to |x|, |y| <=
half_width, and a robot pressed into the wall by a clip no longer moves as the pair rows assume (a
30-robot soak with the shield had 8 collision pair-steps next to the wall before walls were rows). For
each wall, with distance s = half_width - x (along its inward normal) and speed towards it c, the same
argument gives the row  g (-u_x) >= a c - (1 - a) s / dt  (robot alone responsible), so no clip happens.

Each robot needs only neighbours within ``sensing_radius``: beyond it, with the fastest closing
speed the dynamics reach, no half-plane can bind any command of the box. ``filter`` runs every
robot's QP from its own neighbourhood (one block-diagonal OSQP call, identical to K separate solves);
``filter_one`` is the same computation for one robot, as a robot or a bridge would run it.
Commands that already satisfy every half-plane are returned unchanged, bit for bit.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from .config import WorldConfig


class ShieldError(ValueError):
    """The shield was given inputs it cannot filter (wrong shapes, non-finite states)."""


class SafetyShield:
    """Filters velocity offsets so that no two robots come closer than 2R (see the module docstring).

    cfg: the world (radius, dt, damping, mass, sensitivity). margin: extra distance kept beyond 2R
    (world units; default R / 10, absorbs solver tolerance and velocity estimates off the model).
    walls: also keep every robot's centre inside the arena wall |x|, |y| <= half_width (module docstring).
    sensing_radius: neighbours farther than this are ignored (default: the smallest radius beyond
    which no half-plane can bind). responsibility: each robot's share of a pair's avoidance when both
    cooperate (1/2 = reciprocal). slack_weight: cost per unit of half-plane violation (an exact
    penalty: above the sum of the QP's multipliers, so a feasible QP is solved without violation;
    |u - u_nom| <= 2 sqrt 2 keeps them small, and a larger weight only hurts OSQP's conditioning).
    """

    def __init__(self, cfg: WorldConfig | None = None, margin: float | None = None,
                 sensing_radius: float | None = None, responsibility: float = 0.5,
                 slack_weight: float = 100.0, walls: bool = True):
        self.cfg = cfg or WorldConfig()
        self.walls = bool(walls)
        r = self.cfg.radius
        self.margin = 0.1 * r if margin is None else float(margin)
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise ShieldError(f"shield margin must be a finite distance >= 0, got {margin!r}")
        if not (0.0 < responsibility <= 1.0):
            raise ShieldError(f"shield responsibility must lie in (0, 1], got {responsibility!r}")
        if not slack_weight > 0:
            raise ShieldError(f"shield slack_weight must be > 0, got {slack_weight!r}")
        self.responsibility = float(responsibility)
        self.slack_weight = float(slack_weight)
        self.a = 1.0 - self.cfg.damping
        self.g = self.cfg.velocity_gain
        # no row can bind once rho b <= -|n|_1 (>= -sqrt 2) for the fastest closing speed c_peak:
        # both robots at terminal speed on the diagonal, head on; + R of headroom for measured velocities
        self.c_peak = 2 * math.sqrt(2.0) * self.cfg.terminal_speed
        share = min(self.responsibility, 1.0)
        free_gap = (self.a * self.c_peak + math.sqrt(2.0) * self.g / share) * self.cfg.dt / (1.0 - self.a)
        reach = 3 * r + self.margin + free_gap
        self.min_sensing_radius = reach
        self.sensing_radius = reach if sensing_radius is None else float(sensing_radius)
        if not (math.isfinite(self.sensing_radius) and self.sensing_radius > 2 * r):
            raise ShieldError(f"shield sensing_radius must exceed 2R = {2 * r:g}, got {sensing_radius!r}")
        self.reset()

    # ---- bookkeeping ------------------------------------------------------------------------------
    def reset(self, starts=None, goals=None) -> None:
        """Start a new episode: clears the counters in ``stats``."""
        self.stats = {"steps": 0, "robots_changed": 0, "infeasible": 0, "max_violation": 0.0,
                      "max_change": 0.0}

    def closing_speed_limit(self, gap):
        """The largest closing speed after this step from which coasting keeps the pair `gap` (beyond
        2R + margin) from touching: (1 - a) gap / dt. Negative gaps ask for an opening speed."""
        return (1.0 - self.a) * np.asarray(gap, dtype=np.float64) / self.cfg.dt

    # ---- the half-planes ----------------------------------------------------------------------------
    def _pair_terms(self, p_rel, v_rel):
        """n [m, 2], closing speed c [m] and gap [m] for relative positions p_i - p_j and velocities."""
        d = np.linalg.norm(p_rel, axis=1)
        # coincident robots have no direction: any fixed one keeps the constraint pair consistent
        n = np.where(d[:, None] > 1e-12, p_rel / np.maximum(d, 1e-12)[:, None], np.array([1.0, 0.0]))
        c = -(n * v_rel).sum(axis=1)
        return n, c, d - 2 * self.cfg.radius - self.margin

    def _bound(self, c, gap, other_cooperates):
        """Right-hand side of the robot's row n . u >= bound: its share of b = (a c - c_max) / g."""
        b = (self.a * c - self.closing_speed_limit(gap)) / self.g
        return np.where(other_cooperates, self.responsibility, 1.0) * b

    def half_planes(self, pos_i, vel_i, neighbor_pos, neighbor_vel, neighbor_cooperative=None):
        """Robot i's half-planes {u : normals @ u >= bounds} from its neighbours' relative states.

        pos_i, vel_i [2]; neighbor_pos, neighbor_vel [m, 2]; neighbor_cooperative bool [m] (default
        all): a neighbour that does not run a shield leaves robot i the whole of the avoidance."""
        neighbor_pos = np.asarray(neighbor_pos, dtype=np.float64).reshape(-1, 2)
        neighbor_vel = np.asarray(neighbor_vel, dtype=np.float64).reshape(-1, 2)
        n, c, gap = self._pair_terms(np.asarray(pos_i, dtype=np.float64)[None] - neighbor_pos,
                                     np.asarray(vel_i, dtype=np.float64)[None] - neighbor_vel)
        coop = (np.ones(len(n), bool) if neighbor_cooperative is None
                else np.asarray(neighbor_cooperative, dtype=bool).reshape(-1))
        return n, self._bound(c, gap, coop)

    _WALL_NORMALS = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])   # inward, walls +x -x +y -y

    def wall_half_planes(self, pos, vel):
        """(robot index [m], inward normals [m, 2], bounds [m]) of the arena-wall rows that some command
        of the box could violate; empty when walls is off. pos, vel [K, 2]."""
        if not self.walls:
            return np.zeros(0, int), np.zeros((0, 2)), np.zeros(0)
        k = len(pos)
        normal = np.tile(self._WALL_NORMALS, (k, 1))
        robot = np.repeat(np.arange(k), 4)
        # distance to each wall along its inward normal, and speed towards it
        gap = self.cfg.half_width + (normal * pos[robot]).sum(axis=1)
        c = -(normal * vel[robot]).sum(axis=1)
        bound = self._bound(c, gap, np.zeros(len(gap), bool))
        keep = bound > -1.0
        return robot[keep], normal[keep], bound[keep]

    # ---- filtering ----------------------------------------------------------------------------------
    def filter(self, pos, vel, u, cooperative=None) -> np.ndarray:
        """Safe offsets [K, 2] for all robots, each from its own neighbours within sensing_radius.

        pos, vel, u [K, 2]; cooperative bool [K] (default all): robots that are not (no fresh command,
        held still) keep their u and count as non-cooperating obstacles for the others."""
        pos, vel, u = (self._check(name, x) for name, x in (("pos", pos), ("vel", vel), ("u", u)))
        if not (pos.shape == vel.shape == u.shape):
            raise ShieldError(f"pos, vel and u must all be [K, 2], got {pos.shape}, {vel.shape}, {u.shape}")
        k = len(pos)
        coop = np.ones(k, bool) if cooperative is None else np.asarray(cooperative, dtype=bool).reshape(k)
        u_nom = np.clip(u, -1.0, 1.0)
        self.stats["steps"] += 1
        pairs = (cKDTree(pos).query_pairs(self.sensing_radius, output_type="ndarray") if k >= 2
                 else np.zeros((0, 2), int))
        i, j = pairs[:, 0], pairs[:, 1]
        n, c, gap = self._pair_terms(pos[i] - pos[j], vel[i] - vel[j])
        # each pair gives robot i the row n . u_i >= rho b and robot j the row -n . u_j >= rho b
        wall_robot, wall_normal, wall_bound = self.wall_half_planes(pos, vel)
        robot = np.concatenate([i, j, wall_robot])
        normal = np.concatenate([n, -n, wall_normal])
        bound = np.concatenate([self._bound(np.concatenate([c, c]), np.concatenate([gap, gap]),
                                            coop[np.concatenate([j, i])]), wall_bound])
        # rows of robots that do not cooperate, and rows no command of the box can violate, drop out
        keep = coop[robot] & (bound > -np.abs(normal).sum(axis=1))
        robot, normal, bound = robot[keep], normal[keep], bound[keep]
        if len(bound) == 0:
            return u_nom
        violated = bound - (normal * u_nom[robot]).sum(axis=1) > 0
        if not violated.any():
            return u_nom
        # only robots with a violated row are solved; their other rows come along
        changed = np.unique(robot[violated])
        rows = np.isin(robot, changed)
        u_safe = u_nom.copy()
        u_safe[changed] = self._solve(changed, robot[rows], normal[rows], bound[rows], u_nom)
        self.stats["robots_changed"] += len(changed)
        self.stats["max_change"] = max(self.stats["max_change"],
                                       float(np.abs(u_safe[changed] - u_nom[changed]).max()))
        return u_safe

    def filter_one(self, pos_i, vel_i, u_i, neighbor_pos, neighbor_vel, neighbor_cooperative=None) -> np.ndarray:
        """One robot's safe offset [2] from its own state and its neighbours' (what each robot, or a
        bridge handling one robot's command, runs). Neighbours beyond sensing_radius are ignored."""
        pos_i = np.asarray(pos_i, dtype=np.float64).reshape(2)
        u_nom = np.clip(np.asarray(u_i, dtype=np.float64).reshape(1, 2), -1.0, 1.0)
        neighbor_pos = np.asarray(neighbor_pos, dtype=np.float64).reshape(-1, 2)
        near = np.linalg.norm(neighbor_pos - pos_i, axis=1) <= self.sensing_radius
        coop = None if neighbor_cooperative is None else np.asarray(neighbor_cooperative, bool).reshape(-1)[near]
        normal, bound = self.half_planes(pos_i, vel_i, neighbor_pos[near],
                                         np.asarray(neighbor_vel, dtype=np.float64).reshape(-1, 2)[near], coop)
        _, wall_normal, wall_bound = self.wall_half_planes(pos_i[None], np.asarray(vel_i, np.float64).reshape(1, 2))
        normal, bound = np.concatenate([normal, wall_normal]), np.concatenate([bound, wall_bound])
        self.stats["steps"] += 1
        if len(bound) == 0 or np.all(normal @ u_nom[0] >= bound):
            return u_nom[0]
        self.stats["robots_changed"] += 1
        out = self._solve(np.array([0]), np.zeros(len(bound), int), normal, bound, u_nom)[0]
        self.stats["max_change"] = max(self.stats["max_change"], float(np.abs(out - u_nom[0]).max()))
        return out

    def _solve(self, robots, row_robot, normal, bound, u_nom) -> np.ndarray:
        """The per-robot QPs  min |u - u_nom|^2 / 2 + w t  s.t. normal . u + t >= bound, t >= 0,
        u in [-1, 1]^2, stacked block-diagonally (variables [u_x, u_y, t] per robot) in one OSQP call."""
        import osqp

        m = len(robots)
        slot = np.full(int(robots.max()) + 1, -1)
        slot[robots] = np.arange(m)
        r = slot[row_robot]
        nrows = len(bound)
        P = sparse.diags(np.tile([1.0, 1.0, 0.0], m), format="csc")
        q = np.tile([0.0, 0.0, self.slack_weight], m)
        q[0::3], q[1::3] = -u_nom[robots, 0], -u_nom[robots, 1]
        # rows: half-planes, then box on u and t >= 0 as identity rows
        cols = np.concatenate([3 * r, 3 * r + 1, 3 * r + 2])
        data = np.concatenate([normal[:, 0], normal[:, 1], np.ones(nrows)])
        row_idx = np.tile(np.arange(nrows), 3)
        A = sparse.vstack([sparse.csc_matrix((data, (row_idx, cols)), shape=(nrows, 3 * m)),
                           sparse.identity(3 * m, format="csc")], format="csc")
        lower = np.concatenate([bound, np.tile([-1.0, -1.0, 0.0], m)])
        upper = np.concatenate([np.full(nrows, np.inf), np.tile([1.0, 1.0, np.inf], m)])
        solver = osqp.OSQP()
        solver.setup(P, q, A, lower, upper, verbose=False, eps_abs=1e-5, eps_rel=1e-5, polishing=True,
                     max_iter=20000)
        result = solver.solve(raise_error=False)
        x = result.x
        if x is None or not np.all(np.isfinite(x)):
            # the solver gave up (never seen in tests): brake along the summed normals, the safe default
            self.stats["infeasible"] += m
            push = np.zeros((m, 2))
            np.add.at(push, r, normal)
            norm = np.linalg.norm(push, axis=1, keepdims=True)
            return np.clip(np.where(norm > 0, push / np.maximum(norm, 1e-12), u_nom[robots]), -1, 1)
        u = np.clip(x.reshape(m, 3)[:, :2], -1.0, 1.0)
        violation = bound - (normal * u[r]).sum(axis=1)
        worst = float(violation.max(initial=0.0))
        if worst > 1e-6:
            self.stats["infeasible"] += int(len(np.unique(r[violation > 1e-6])))
        self.stats["max_violation"] = max(self.stats["max_violation"], worst)
        return u

    @staticmethod
    def _check(name, x) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 2:
            raise ShieldError(f"{name} must be [K, 2], got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ShieldError(f"{name} holds non-finite values; the shield needs finite states and commands")
        return x
