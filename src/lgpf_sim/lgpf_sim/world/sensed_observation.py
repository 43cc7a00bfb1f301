"""The sensed observations (the sensed kinds of observation_kinds.KINDS, specs ``sensed/1`` .. ``sensed/4``):
what a robot knows from the shared goal list and the robots within its sensing radius, one implementation for
numpy and torch.

The paper's observation (``lgpf_sim.world.observation``) gives a robot its k nearest goals and robots but
not whether a goal is already held, so a robot whose nearest goals are all held hovers beside them
while a free goal further off stays empty. This observation adds what the robot can see about that,
and nothing it cannot: a goal counts as held when a robot the observer senses (within
``sensing_radius``, itself excluded) is closer than R to it. Goals beyond what it senses are not known
to be held. Positions are divided by the arena's half-width, so one actor can serve arenas scaled
with K.

Per robot (the slots: observation_kinds.KINDS[kind].slots(k), sensed_layout here): own velocity, own position /
half_width; the k nearest goals (goal - own position, nearest first) and their held flags (1 held, 0 not known
held); the k nearest sensed robots (other - own position) and their presence flags, zero beyond the robots
sensed; the nearest goal not known to be held (goal - own position) and a flag that one exists. With
velocities (sensed/2 and after), the k nearest sensed robots' velocities minus its own (zero in empty slots).
With claims (sensed/4, which also remembers: observation.WorldObserver), the free-goal slot skips goals another
robot claims (claimed_goals), so several robots off their goals do not all head for the one free goal nearest
to them; where every goal not known held is claimed, the slot is the one without claims.

Two paths give the same numbers: dense distance matrices (and the claims' [..., K, K, G]) for small teams, and
above array_backend.SENSED_DENSE_MAX_K robots SensedNeighbourhood, which works from a spatial index's pair lists
at O(K) memory beyond the [K, G] held flags (sensed_search).
"""
from __future__ import annotations

import numpy as np

from .array_backend import (SENSED_DENSE_MAX_K, NearestPoints, _tree, amin, any_along, arange_like, cast_like, clip,
                            concat, cross_pairs_within, distances, full_like, gather_points, like, min_and_argmin,
                            nearest_k, norm, pad, pairs_within, point_distances, relative_points, search_method,
                            smallest_k, take, to_numpy, where)
from .observation_kinds import KINDS


def sensed_layout(k: int, velocities: bool = False) -> dict[str, slice]:
    """Where each part of a sensed observation (sensed/1, or with velocities sensed/2 .. sensed/4) sits in one
    robot's observation (observation_kinds' slots)."""
    return KINDS["sensed_velocities" if velocities else "sensed"].slots(k)


def sensed_obs_dim(k: int, velocities: bool = False) -> int:
    """Length of one robot's sensed observation for k nearest goals and k sensed robots."""
    return KINDS["sensed_velocities" if velocities else "sensed"].dim(k)


def sensed_search(method: str, pos, goals) -> str:
    """The path a sensed observation of robots pos [..., K, 2] and goals [..., G, 2] takes: 'dense' or 'kdtree' as
    given, 'auto': kdtree above SENSED_DENSE_MAX_K robots (array_backend.search_method; no blocks path)."""
    return search_method(method, pos, goals, max_k=SENSED_DENSE_MAX_K, blocks=False)


STALL_SPEED = 0.1   # a robot slower than this, off every goal while one not known held exists, has stalled


def stalled(obs, k: int, radius: float):
    """[...] booleans from sensed observations [..., D] (any sensed spec): the robot moves slower than
    STALL_SPEED, no goal lies within radius of it, and a goal not known held exists farther than radius. The
    steps FreeGoalOrcaController's stall options and the imitation's stall weight act on."""
    slots = sensed_layout(k)    # the sensed/1 part, which sensed/2 starts with
    slow = norm(obs[..., slots["vel"]]) < STALL_SPEED
    off_goal = norm(obs[..., slots["goal_rel"]][..., :2]) > radius
    free_far = (obs[..., slots["free_exists"]][..., 0] > 0.5) & (norm(obs[..., slots["free_rel"]]) > radius)
    return slow & off_goal & free_far


def sensed_robots(obs, k: int):
    """(relative positions [..., k, 2], present [..., k] booleans) of the robots a sensed observation [..., D]
    (any sensed spec: they share the sensed/1 layout at the front) holds."""
    slots = sensed_layout(k)
    rel = obs[..., slots["robot_rel"]].reshape(*obs.shape[:-1], k, 2)
    return rel, obs[..., slots["present"]] > 0.5


def closest_sensed(obs, k: int):
    """[...] distance to the nearest sensed robot from sensed observations [..., D] (inf where none is sensed)."""
    rel, present = sensed_robots(obs, k)
    dist = norm(rel)
    return amin(where(present, dist, full_like(dist, float("inf"))), -1)


def approaching(obs, k: int, radius: float, horizon: float):
    """[...] booleans from sensed/2, sensed/3 or sensed/4 observations [..., D]: some sensed robot comes closer than
    2 R to the robot within `horizon` seconds if both keep their velocities (the nearest point of the relative path,
    from the sensed relative positions and velocities). The steps where avoidance is decided."""
    if obs.shape[-1] < sensed_obs_dim(k, velocities=True):
        raise ValueError(f"approaching needs the sensed robots' velocities (sensed/2, sensed/3 or sensed/4, "
                         f"D = {sensed_obs_dim(k, velocities=True)}), got D = {obs.shape[-1]}")
    rel, present = sensed_robots(obs, k)
    rel_vel = obs[..., sensed_layout(k, velocities=True)["robot_vel"]].reshape(*obs.shape[:-1], k, 2)
    closing = -(rel * rel_vel).sum(-1)                     # > 0 while the two approach
    speed2 = (rel_vel * rel_vel).sum(-1)
    when = closing / (speed2 + 1e-12)
    when = clip(when, 0.0, horizon)
    nearest = norm(rel + rel_vel * when[..., None])
    hit = (nearest < 2 * radius) & present
    return any_along(hit, -1)


def _senses(robot_dist, sensing_radius: float):
    """[..., K, K] booleans: robot i senses robot j (robot_dist with +inf on the diagonal)."""
    # "< inf" as well: with an infinite sensing radius the +inf diagonal would pass "<= radius"
    return (robot_dist <= sensing_radius) & (robot_dist < float("inf"))


def held_goals(goal_dist, robot_dist, radius: float, sensing_radius: float):
    """[..., K, G] booleans: goal g is known held by robot i (a robot i senses is closer than R to g).

    goal_dist [..., K, G]; robot_dist [..., K, K] with +inf on the diagonal (a robot does not sense
    itself, so its own goal is never held for it)."""
    sensed = cast_like(_senses(robot_dist, sensing_radius), goal_dist)
    occupied = cast_like(goal_dist < radius, goal_dist)
    return (sensed @ occupied) > 0.5


def remember_held(memory, goal_dist, robot_dist, radius: float, sensing_radius: float):
    """[..., K, G] booleans: the goals each robot knows held now or remembers held (sensed/3).

    memory [..., K, G] (None: nothing remembered) is what the robot knew the step before. A goal it sees
    held now is remembered; a remembered goal is forgotten only when the robot sees it free: every robot
    within R of it would be sensed (goal distance + R <= sensing_radius) and none is. goal_dist and
    robot_dist as held_goals'."""
    held = held_goals(goal_dist, robot_dist, radius, sensing_radius)
    if memory is None:
        return held
    in_view = goal_dist + radius <= sensing_radius
    return held | (memory & ~in_view)


def claimed_goals(held, goal_dist, robot_dist, radius: float, sensing_radius: float):
    """[..., K, G] booleans: goal g is claimed for robot i, i.e. some robot j that i senses stands off every goal
    (no goal within R), is nearer to g than i is, and g is j's nearest goal among those not known held to i.

    held [..., K, G] (what each robot knows held: held_goals or remember_held); goal_dist and robot_dist as
    held_goals'. It is the first round of a greedy assignment among the robots i senses, from i's knowledge
    alone: a robot on a goal is never claimed off it (a robot off every goal is farther than R from it)."""
    inf = float("inf")
    sensed = _senses(robot_dist, sensing_radius)                                       # [..., i, j]
    # j's distances to the goals i does not know held: [..., i, j, G]
    open_for = where(held[..., :, None, :], inf, goal_dist[..., None, :, :])
    pick_dist, pick = min_and_argmin(open_for)
    off_goal = amin(goal_dist, -1) > radius
    claims = sensed & off_goal[..., None, :] & (pick_dist < take(goal_dist, pick))   # [..., i, j]
    return ((pick[..., None] == arange_like(goal_dist.shape[-1], pick)) & claims[..., None]).any(-2)


def observe_sensed(pos, vel, goals, k: int, *, radius: float, half_width: float, sensing_radius: float,
                   goal_dist=None, robot_dist=None, velocities: bool = False, held=None, claims: bool = False,
                   method: str = "auto"):
    """Sensed observations [..., K, sensed_obs_dim(k, velocities)] of every robot (sensed_layout: sensed/1, or
    sensed/2 with velocities; claims: the free-goal slot skips claimed goals).

    pos, vel [..., K, 2]; goals [..., G, 2]. goal_dist [..., K, G] and robot_dist [..., K, K] may be passed when
    already computed (the vec env's step); they imply the dense path. method: 'dense' (distance matrices and
    the [..., K, K, G] of the claims), 'kdtree' (SensedNeighbourhood: pair lists from a spatial index; tensors
    through numpy) or 'auto' (sensed_search). Both give the same numbers."""
    if pos.shape[-1] != 2 or vel.shape != pos.shape or goals.shape[-1] != 2:
        raise ValueError(f"observe_sensed expects pos and vel [..., K, 2] and goals [..., G, 2]; got pos "
                         f"{tuple(pos.shape)}, vel {tuple(vel.shape)}, goals {tuple(goals.shape)}")
    if k < 1 or not sensing_radius > 0 or not half_width > 0:
        raise ValueError(f"need k >= 1, sensing_radius > 0 and half_width > 0; got {k}, {sensing_radius}, "
                         f"{half_width}")
    method = sensed_search(method, pos, goals)
    lead = pos.shape[:-1]
    n_robots, n_goals = pos.shape[-2], goals.shape[-2]
    if goal_dist is None and robot_dist is None and method == "kdtree":
        return observe_sensed_indexed(pos, vel, goals, k, radius=radius, half_width=half_width,
                                      sensing_radius=sensing_radius, velocities=velocities, claims=claims,
                                      held=held)[0]
    goal_dist, robot_dist = distances(pos, goals, goal_dist, robot_dist)   # +inf diagonal: no robot senses itself
    if held is None:
        held = held_goals(goal_dist, robot_dist, radius, sensing_radius)

    take_goals = min(k, n_goals)
    goal_index = smallest_k(goal_dist, take_goals)
    goal_rel = pad((gather_points(goals, goal_index) - pos[..., :, None, :]), k, -2)
    goal_held = pad(cast_like(take(held, goal_index), pos), k, -1)

    inf = float("inf")
    sensed_dist = where(robot_dist <= sensing_radius, robot_dist, full_like(robot_dist, inf))
    take_robots = min(k, n_robots - 1)
    if take_robots > 0:
        robot_index = smallest_k(sensed_dist, take_robots)
        present = take(sensed_dist, robot_index) < inf
        mask = cast_like(present, pos)[..., None]
        robot_rel = (gather_points(pos, robot_index) - pos[..., :, None, :]) * mask
        robot_vel = (gather_points(vel, robot_index) - vel[..., :, None, :]) * mask
        robot_rel, robot_vel = pad(robot_rel, k, -2), pad(robot_vel, k, -2)
        present = pad(cast_like(present, pos), k, -1)
    else:
        robot_rel = robot_vel = pad(pos[..., :, None, :][..., :0, :], k, -2)
        present = pad(pos[..., :0], k, -1)

    free_dist = where(held, full_like(goal_dist, inf), goal_dist)
    if claims:
        unclaimed = where(claimed_goals(held, goal_dist, robot_dist, radius, sensing_radius),
                           full_like(goal_dist, inf), free_dist)
        some_left = any_along(unclaimed < inf, -1, keepdims=True)
        free_dist = where(some_left, unclaimed, free_dist)
    free_index = smallest_k(free_dist, 1)
    free_exists = take(free_dist, free_index) < inf
    free_rel = (gather_points(goals, free_index) - pos[..., :, None, :])[..., 0, :] * cast_like(free_exists, pos)

    parts = [vel, pos / half_width, goal_rel.reshape(*lead, 2 * k), goal_held,
             robot_rel.reshape(*lead, 2 * k), present, free_rel, cast_like(free_exists, pos)]
    if velocities:
        parts.append(robot_vel.reshape(*lead, 2 * k))
    return concat(parts, axis=-1)


# ---- the indexed path: the same observations from a spatial index, O(K) memory per world ------------------------

_CANDIDATES = 8    # nearest goals per robot looked up at once; the few that need more get _MORE_CANDIDATES, then rows
_MORE_CANDIDATES = 40


class SensedNeighbourhood:
    """One world's sensed neighbourhood from KD-trees (numpy pos [K, 2], goals [G, 2]): who senses whom, which
    robot stands within R of which goal, each robot's nearest goals; what held_goals, remember_held,
    claimed_goals and observe_sensed compute from dense [K, K] and [K, K, G] arrays, from pair lists instead
    (what each robot knows held stays a [K, G] boolean array). Every distance that is compared or ordered is the
    dense path's (array_backend.point_distances; the tree's own only away from any threshold), so both paths give
    the same observations."""

    def __init__(self, pos, goals, radius: float, sensing_radius: float, nearest_goals: NearestPoints | None = None):
        """nearest_goals: the goals' NearestPoints for _CANDIDATES nearest (nearest_goals_of), kept from one step
        to the next by the caller; None: looked up afresh."""
        self.pos, self.goals = pos, goals
        self.radius, self.sensing_radius = float(radius), float(sensing_radius)
        k, g = len(pos), len(goals)
        robot_tree = _tree(pos) if k else None
        goal_tree = (nearest_goals.tree if nearest_goals is not None else _tree(goals)) if g else None
        # who senses whom, both ways, grouped by observer, nearest first (each robot's k nearest sensed: observe)
        self.sense_i, self.sense_j, self._sense_q = _grouped_pairs(*pairs_within(pos, sensing_radius, tree=robot_tree),
                                                                   k, sensing_radius)
        self.sense_start = np.zeros(k + 1, np.intp)
        np.cumsum(np.bincount(self.sense_i, minlength=k), out=self.sense_start[1:])
        self._robot_tree = robot_tree
        if g:
            # each robot's nearest goals (the goal slots, its pick and its free goal come from them)
            self.cand, self.cand_dist = (nearest_k(goals, pos, min(g, _CANDIDATES), tree=goal_tree)
                                         if nearest_goals is None else nearest_goals.query(pos))
            within = self.cand_dist < radius
            if within[:, -1].any() and g > _CANDIDATES:      # a robot within R of more goals than it looked up
                occ_robot, occ_goal, _ = cross_pairs_within(pos, goals, radius, strict=True, tree_a=robot_tree,
                                                            tree_b=goal_tree)
            else:
                occ_robot, slot = np.nonzero(within)
                occ_goal = self.cand[occ_robot, slot]
        else:
            self.cand, self.cand_dist = np.zeros((k, 0), np.intp), np.zeros((k, 0), pos.dtype)
            occ_robot = occ_goal = np.zeros(0, np.intp)
        self.occ_robot, self.occ_goal = occ_robot, occ_goal
        self._goal_tree = goal_tree
        self._more = None       # _more_candidates: looked up on demand

    def _nearest_sensed(self, k: int):
        """(index [K, k], present [K, k]) of nearest_k(pos, pos, k, exclude_self=True, upper=sensing_radius): each
        robot's k nearest sensed robots, from the grouped pairs, whose fixed-point distances order them exactly
        where no two of a robot's k + 1 nearest share one; where two do (all but never), nearest_k itself."""
        n, pairs = len(self.pos), len(self.sense_j)
        start, count = self.sense_start[:-1], np.diff(self.sense_start)
        slot = np.arange(k + 1)
        at = np.minimum(start[:, None] + slot, max(pairs - 1, 0))
        q = self._sense_q[at] if pairs else np.zeros((n, k + 1), np.int64)
        if ((q[:, 1:] == q[:, :-1]) & (slot[1:] < count[:, None])).any():
            index, dist = nearest_k(self.pos, self.pos, k, exclude_self=True, tree=self._robot_tree,
                                    upper=self.sensing_radius)
            return index, dist < np.inf
        present = slot[:k] < count[:, None]
        return (np.where(present, self.sense_j[at[:, :k]], n) if pairs else np.full((n, k), n, np.intp)), present

    def _observers_of(self, robots):
        """(which [n], observer [n]): for each robot in robots, every robot that senses it (sensing is mutual)."""
        start, stop = self.sense_start[robots], self.sense_start[robots + 1]
        count = stop - start
        which = np.repeat(np.arange(len(robots)), count)
        offset = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        return which, self.sense_j[np.repeat(start, count) + offset]

    def held(self):
        """[K, G] booleans: held_goals from the pair lists (goal g held for i: a robot i senses is within R of it)."""
        out = np.zeros((len(self.pos), len(self.goals)), dtype=bool)
        which, observer = self._observers_of(self.occ_robot)
        out.reshape(-1)[observer * len(self.goals) + self.occ_goal[which]] = True
        return out

    def remember(self, memory):
        """remember_held from the pair lists: the goals seen held now, and those remembered and not in view. Only
        the remembered goals not held now can be forgotten: their distances decide (d + R <= sensing radius)."""
        held = self.held()
        if memory is None:
            return held
        memory = np.asarray(memory, dtype=bool)
        stale = np.flatnonzero(np.greater(memory, held))     # memory & ~held in one pass
        stale_robot, stale_goal = np.divmod(stale, max(1, len(self.goals)))
        out = memory | held
        d = point_distances(self.pos[stale_robot], self.goals[stale_goal])
        seen = d + self.radius <= self.sensing_radius        # in view exactly as remember_held tests it
        out.reshape(-1)[stale[seen]] = False
        return out

    def _first_open(self, robot, observer, closed):
        """(goal [n], distance [n], found [n]): robot[q]'s nearest goal g with closed[observer[q], g] False (closed
        [K, G] booleans: what each observer counts out), +inf and False where every goal is closed. The nearest
        goal first, then the looked-up candidates, then more of them, then (rarely) the whole row."""
        n, g = len(robot), len(self.goals)
        goal = np.zeros(n, np.intp)
        dist = np.full(n, np.inf, self.pos.dtype)
        if n == 0 or g == 0:
            return goal, dist, np.zeros(n, bool)
        flat = closed.reshape(-1)          # flat indices: far cheaper than 2-D fancy indexing
        row = observer * g
        nearest = self.cand[:, 0][robot]
        hit = ~flat[row + nearest]
        goal[hit], dist[hit] = nearest[hit], self.cand_dist[:, 0][robot[hit]]
        rest = np.flatnonzero(~hit)
        for tier in (self.cand.shape[1], _MORE_CANDIDATES, g):
            if len(rest) == 0:
                break
            if tier >= g:
                # the whole row of those few (dense argmin: lowest index on ties)
                step = max(1, (1 << 20) // g)
                for s in range(0, len(rest), step):
                    q = rest[s:s + step]
                    at = self.pos[robot[q]]
                    x = at[:, 0, None] - self.goals[None, :, 0]     # point_distances, broadcast
                    y = at[:, 1, None] - self.goals[None, :, 1]
                    row = np.sqrt(x * x + y * y)
                    np.putmask(row, closed[observer[q]], np.inf)
                    best = row.argmin(axis=1)
                    goal[q], dist[q] = best, row[np.arange(len(q)), best]
                break
            if tier == self.cand.shape[1]:
                cand, cand_dist = self.cand[robot[rest]], self.cand_dist[robot[rest]]
            else:
                cand, cand_dist = self._more_candidates(robot[rest], tier)
            is_open = ~flat[row[rest, None] + cand]
            first = is_open.argmax(axis=1)
            ok = is_open[np.arange(len(rest)), first]
            q = rest[ok]
            goal[q], dist[q] = cand[ok, first[ok]], cand_dist[ok, first[ok]]
            rest = rest[~ok]
        return goal, dist, dist < np.inf

    def _more_candidates(self, robots, tier: int):
        """(goal [n, tier], distance [n, tier]): the tier nearest goals of robots [n], each robot looked up once a
        step (the claims and the free goal both come here)."""
        if self._more is None:
            self._more = (np.zeros((len(self.pos), tier), np.intp), np.zeros((len(self.pos), tier), self.pos.dtype),
                          np.zeros(len(self.pos), bool))
        cand, dist, known = self._more
        new = np.unique(robots[~known[robots]])
        if len(new):
            cand[new], dist[new] = nearest_k(self.goals, self.pos[new], tier, tree=self._goal_tree)
            known[new] = True
        return cand[robots], dist[robots]

    def claimed(self, held, into=None):
        """[K, G] booleans: claimed_goals from the pair lists, for held [K, G] (what each robot knows held); with
        into ([K, G] booleans), the claims are set True in it instead (and it is returned)."""
        out = np.zeros(held.shape, dtype=bool) if into is None else into
        if len(self.goals) == 0:
            return out
        off_goal = self.cand_dist[:, 0] > self.radius
        pair = np.flatnonzero(off_goal[self.sense_j])
        i, j = self.sense_i[pair], self.sense_j[pair]
        pick, pick_dist, found = self._first_open(j, i, held)
        i, pick, pick_dist = i[found], pick[found], pick_dist[found]
        claim = pick_dist < point_distances(self.pos[i], self.goals[pick])
        out.reshape(-1)[i[claim] * len(self.goals) + pick[claim]] = True
        return out

    def observe(self, vel, k: int, half_width: float, velocities: bool, held, claims: bool):
        """observe_sensed's observation [K, D] of this world (held [K, G]: what each robot knows held), written
        into one array part by part (sensed_layout)."""
        pos, goals = self.pos, self.goals
        n, g = len(pos), len(goals)
        slots = sensed_layout(k, velocities)
        out = np.zeros((n, sensed_obs_dim(k, velocities)), pos.dtype)
        out[:, slots["vel"]] = vel
        out[:, slots["pos"]] = pos / half_width
        take_goals = min(k, g)
        if take_goals:
            index = self.cand[:, :take_goals]
            out[:, slots["goal_rel"]][:, :2 * take_goals] = relative_points(goals, index, pos).reshape(n, -1)
            out[:, slots["goal_held"]][:, :take_goals] = held.reshape(-1)[np.arange(n)[:, None] * g + index]
        if n > 1:
            # the k nearest sensed robots
            index, present = self._nearest_sensed(k)
            missing = None if present.all() else ~present
            index = index if missing is None else np.where(present, index, 0)
            parts = [("robot_rel", pos)] + ([("robot_vel", vel)] if velocities else [])
            for name, values in parts:
                rel = relative_points(values, index, values)
                if missing is not None:
                    rel[missing] = 0.0
                out[:, slots[name]] = rel.reshape(n, 2 * k)
            out[:, slots["present"]] = present
        rows = np.arange(n)
        free, _, free_found = self._first_open(rows, rows, self.claimed(held, into=held.copy()) if claims else held)
        if claims:
            # every goal not known held is claimed: sensed/2's slot
            left = np.flatnonzero(~free_found)
            free[left], _, free_found[left] = self._first_open(left, left, held)
        out[free_found, slots["free_rel"]] = goals[free[free_found]] - pos[free_found]
        out[:, slots["free_exists"].start] = free_found
        return out


def _grouped_pairs(i, j, d, count: int, reach: float):
    """(observer, other, q) of the pairs i < j [P] of count robots, d <= reach apart, both ways: sorted by observer,
    then by distance, then by other, in one sort of integer keys (observer, q, other), q each distance in fixed
    point (q_a < q_b only where d_a < d_b; equal q: too near to tell)."""
    bits = max(1, (count - 1).bit_length())
    q_bits = 63 - 2 * bits
    if q_bits < 1:
        raise ValueError(f"{count} robots are too many to sort their pairs by one 64-bit key")
    top = (1 << q_bits) - 1
    q = np.minimum((d * (top / reach)).astype(np.int64), top) if np.isfinite(reach) else np.zeros(len(d), np.int64)
    q <<= bits
    shift = q_bits + bits
    keys = np.concatenate([(i.astype(np.int64) << shift) | q | j, (j.astype(np.int64) << shift) | q | i])
    keys.sort()
    return keys >> shift, keys & ((1 << bits) - 1), (keys >> bits) & top


def nearest_goals_of(goals, kept: NearestPoints | None = None) -> NearestPoints:
    """The NearestPoints of SensedNeighbourhood's goal candidates for goals [G, 2] (numpy): kept if it serves
    them, else a new one."""
    count = min(len(goals), _CANDIDATES)
    return kept if kept is not None and kept.matches(goals, count) else NearestPoints(goals, count)


def observe_sensed_indexed(pos, vel, goals, k: int, *, radius: float, half_width: float, sensing_radius: float,
                           velocities: bool = False, claims: bool = False, held=None, memory=None,
                           remember: bool = False, nearest_goals: list | None = None):
    """(observations [..., K, D], held [..., K, G]) of observe_sensed from SensedNeighbourhood, world by world
    (numpy, or tensors through numpy and back to their device). held: what each robot knows held (as
    observe_sensed's); else remember: remember_held of memory (None: nothing remembered); else held_goals.
    nearest_goals: a list the caller keeps from step to step, of each world's NearestPoints (nearest_goals_of),
    updated in place."""
    ref = pos
    pos, vel, goals = to_numpy(pos), to_numpy(vel), to_numpy(goals)
    lead, n, g = pos.shape[:-2], pos.shape[-2], goals.shape[-2]
    goals = np.broadcast_to(goals, (*lead, g, 2))
    flat = [a.reshape(-1, a.shape[-2], 2) for a in (pos, vel, goals)]
    given = None if held is None else to_numpy(held).reshape(-1, n, g)
    recall = None if memory is None else to_numpy(memory).reshape(-1, n, g)
    obs, known = [], []
    for b, (p, v, q) in enumerate(zip(*flat)):
        kept = None
        if nearest_goals is not None:
            nearest_goals.extend([None] * (b + 1 - len(nearest_goals)))
            kept = nearest_goals[b] = nearest_goals_of(q, nearest_goals[b])
        hood = SensedNeighbourhood(p, q, radius, sensing_radius, kept)
        if given is not None:
            known.append(given[b])
        else:
            known.append(hood.remember(None if recall is None else recall[b]) if remember else hood.held())
        obs.append(hood.observe(v, k, half_width, velocities, known[b], claims))
    obs = obs[0] if len(obs) == 1 else np.stack(obs)
    known = known[0] if len(known) == 1 else np.stack(known)
    return like(obs.reshape(*lead, n, -1), ref), like(known.reshape(*lead, n, g), ref)
