"""The robots' observations: the paper's (IV-D), one implementation for numpy and torch, and observe_world /
WorldObserver, which give a world the kind its config names (observation_kinds.KINDS; the sensed kinds are
lgpf_sim.world.sensed_observation's).

The paper's, D = 4 + 4k (its layout: observation_kinds.KINDS["paper"]): own velocity, own position, goal - own
position for the k nearest goals (nearest first), other - own position for the k nearest other robots. Nearest is
true Euclidean distance; slots beyond the number of goals or other robots are zero. Batched over leading
dimensions; a single robot team is a batch of one ([K, 2] inputs).
"""
from __future__ import annotations

import numpy as np

from .array_backend import (DENSE_LIMIT, METHODS, concat, copy_of, distance_blocks, distances, like,
                            nearest_k, relative_points, search_method, smallest_k, to_numpy, zeros_like_shape)
from .observation_kinds import KINDS, kind_of


def obs_dim(k: int) -> int:
    """Length of one robot's paper observation for k nearest goals and k nearest robots."""
    return KINDS["paper"].dim(k)


def _nearest_relative(points, pos, dist, k, exclude_self):
    """Relative positions [..., K, k, 2] of the k nearest points to each robot, zero padded.

    exclude_self: points are the robots themselves, whose own entries in dist are +inf (array_backend.distances).
    """
    n_points = points.shape[-2]
    available = n_points - 1 if exclude_self else n_points
    take = min(k, max(available, 0))
    lead = pos.shape[:-1]
    if take == 0:
        return zeros_like_shape(pos, (*lead, k, 2))
    rel = relative_points(points, smallest_k(dist, take), pos)
    if take < k:
        rel = concat([rel, zeros_like_shape(pos, (*lead, k - take, 2))], axis=-2)
    return rel


def _nearest_relative_kdtree(points, pos, k, exclude_self):
    """numpy spatial-index path of _nearest_relative for large K (array_backend.nearest_k, world by world)."""
    lead = pos.shape[:-2]
    n_robots, n_points = pos.shape[-2], points.shape[-2]
    out = np.zeros((*lead, n_robots, k, 2), dtype=pos.dtype)
    flat_pos = pos.reshape(-1, n_robots, 2)
    flat_points = np.broadcast_to(points, (*lead, n_points, 2)).reshape(-1, n_points, 2)
    flat_out = out.reshape(-1, n_robots, k, 2)
    for b in range(flat_pos.shape[0]):
        index, dist = nearest_k(flat_points[b], flat_pos[b], k, exclude_self=exclude_self)
        found = dist < np.inf
        rows, slots = np.nonzero(found)
        flat_out[b, rows, slots] = flat_points[b][index[rows, slots]] - flat_pos[b][rows]
    return out


def observe_rows(pos_rows, vel_rows, all_pos, goals, k: int, goal_dist_rows, robot_dist_rows):
    """Observations [..., rows, D] of a block of robots, from its precomputed distance rows.

    goal_dist_rows [..., rows, G]; robot_dist_rows [..., rows, K] against all robots, with each
    robot's own entry already +inf (mask_own_entries). The large-K paths work block by block.
    """
    lead = pos_rows.shape[:-1]
    goal_rel = _nearest_relative(goals, pos_rows, goal_dist_rows, k, exclude_self=False)
    robot_rel = _nearest_relative(all_pos, pos_rows, robot_dist_rows, k, exclude_self=True)
    return concat([vel_rows, pos_rows, goal_rel.reshape(*lead, 2 * k), robot_rel.reshape(*lead, 2 * k)], axis=-1)


def _observe_blocks(pos, vel, goals, k, block_entries: int = DENSE_LIMIT):
    """observe's blocks path: dense distance rows, a block of robots at a time (array_backend.distance_blocks)."""
    return concat([observe_rows(pos[..., rows, :], vel[..., rows, :], pos, goals, k, goal_dist, robot_dist)
                   for rows, goal_dist, robot_dist in distance_blocks(pos, goals, block_entries)], axis=-2)


def _observe_kdtree(pos, vel, goals, k):
    """observe's kdtree path: numpy KD-trees world by world (tensors through numpy and back)."""
    p, v, g = to_numpy(pos), to_numpy(vel), to_numpy(goals)
    lead = p.shape[:-1]
    goal_rel = _nearest_relative_kdtree(g, p, k, exclude_self=False)
    robot_rel = _nearest_relative_kdtree(p, p, k, exclude_self=True)
    return like(np.concatenate([v, p, goal_rel.reshape(*lead, 2 * k), robot_rel.reshape(*lead, 2 * k)], axis=-1),
                pos)


def observe(pos, vel, goals, k: int, *, goal_dist=None, robot_dist=None, method: str = "auto",
            block_entries: int = DENSE_LIMIT):
    """Observations [..., K, 4 + 4k] of every robot.

    pos, vel [..., K, 2]; goals [..., G, 2]. goal_dist [..., K, G] and robot_dist [..., K, K] may
    be passed when already computed (they must be Euclidean distances of these very positions).
    method: 'dense' (every distance at once), 'kdtree' (numpy KD-trees; tensors go through numpy), 'blocks'
    (torch: dense distance rows a block of robots at a time, block_entries distances per block), or 'auto'
    (array_backend.search_method: dense for small worlds, beyond that KD-trees, blocks on CUDA); passed distances
    mean dense. All give the same numbers.
    """
    if pos.shape[-1] != 2 or vel.shape != pos.shape or goals.shape[-1] != 2:
        raise ValueError(f"observe expects pos and vel [..., K, 2] and goals [..., G, 2]; got pos "
                         f"{tuple(pos.shape)}, vel {tuple(vel.shape)}, goals {tuple(goals.shape)}")
    if k < 0:
        raise ValueError(f"k must be >= 0, got {k}")
    given = goal_dist is not None or robot_dist is not None
    method = search_method(method, pos, goals)
    if method == "blocks" and not given:
        return _observe_blocks(pos, vel, goals, k, block_entries)
    if method == "kdtree" and not given:
        return _observe_kdtree(pos, vel, goals, k)
    return observe_rows(pos, vel, pos, goals, k, *distances(pos, goals, goal_dist, robot_dist))


def senses_velocities(cfg) -> bool:
    """Whether cfg's observation carries the sensed robots' velocities (ObservationKind.velocities)."""
    return kind_of(cfg.observation).velocities


def world_obs_dim(cfg) -> int:
    """Length of one robot's observation in a world configured by cfg (a WorldConfig)."""
    return kind_of(cfg.observation).dim(cfg.k_nearest)


def _sensed_method(method: str) -> str:
    """observe's method as the sensed observations take it: 'dense' or 'kdtree' as given; 'blocks' (a paper
    observation path for CUDA) and 'auto' leave the choice to them (sensed_observation.sensed_search)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return method if method in ("dense", "kdtree") else "auto"


def observation_spec(cfg) -> str:
    """The name of cfg's observation as actor specs declare it and observation messages carry it."""
    return kind_of(cfg.observation).spec


def observe_world(pos, vel, goals, cfg, *, goal_dist=None, robot_dist=None, method: str = "auto",
                  block_entries: int = DENSE_LIMIT, held=None):
    """Observations [..., K, world_obs_dim(cfg)] of every robot, the kind cfg.observation names, from this
    state alone: for the kinds that remember, what a robot knows on its first step (nothing remembered; step
    after step, WorldObserver carries the memory).

    goal_dist / robot_dist are precomputed distances (either observation uses them); method (observe's) picks
    the search, block_entries serves the paper observation only: the sensed ones take 'dense' or 'kdtree'.
    held [..., K, G] (sensed kinds only): the goals each robot knows held, instead of those it sees held now. An
    assigning kind (sensed/5) is sensed/3's with the free-goal slot from assigned_slot, no choice before (dense
    distances: WorldObserver takes the indexed path at large K)."""
    kind = kind_of(cfg.observation)
    if kind.assigns:
        from .sensed_observation import held_goals
        goal_dist, robot_dist = distances(pos, goals, goal_dist, robot_dist)
        held = held_goals(goal_dist, robot_dist, cfg.radius, cfg.sensing_radius) if held is None else held
        obs = observe_world(pos, vel, goals, cfg.replace(observation="sensed_memory"), goal_dist=goal_dist,
                            robot_dist=robot_dist, held=held)
        return assigned_slot(obs, pos, goals, held, cfg)[0]
    if kind.sensed:
        from .sensed_observation import observe_sensed
        return observe_sensed(pos, vel, goals, cfg.k_nearest, radius=cfg.radius, half_width=cfg.half_width,
                              sensing_radius=cfg.sensing_radius, goal_dist=goal_dist, robot_dist=robot_dist,
                              velocities=kind.velocities, held=held, claims=kind.claims,
                              method=_sensed_method(method))
    if held is not None:
        raise ValueError("held goals are part of the sensed observations only, not of the paper's")
    return observe(pos, vel, goals, cfg.k_nearest, goal_dist=goal_dist, robot_dist=robot_dist, method=method,
                   block_entries=block_entries)


def assigned_slot(obs, pos, goals, held, cfg, previous=None, members=None):
    """(observations, choices) of an assigning kind (ObservationKind.assigns): sensed/3 observations obs with the
    free-goal slot from the neighbourhood assignment (lgpf_sim.world.assignment.write_assigned_slot) at cfg's
    radius, sensing radius and the kind's keep; previous: each robot's choice of the step before (None: none);
    members: the robots planned for (None: all; a silent robot is an obstacle only)."""
    from .assignment import write_assigned_slot
    kind = kind_of(cfg.observation)
    return write_assigned_slot(obs, pos, goals, held, kind.slots(cfg.k_nearest), cfg.radius, cfg.sensing_radius,
                               kind.keep, previous, members)


class WorldObserver:
    """observe_world step after step, for one world ([K, 2] inputs) or a batch of them ([B, K, 2]).

    The kinds that remember (ObservationKind.remembers) carry what each robot knows from one call to the next:
    the goals it has seen held stay known held until it sees them free (sensed_observation.remember_held), so
    a robot searching for a free goal beyond what it senses does not turn back to goals it has already
    seen taken. A world's memory is forgotten when its goal list changes (a new shape), when the robots
    observed change (robot_ids), and on reset. The assigning kinds (sensed/5) carry each robot's choice of the step
before as well (its neighbourhood assignment's keep), forgotten with the memory. The other kinds remember
nothing: observe is observe_world."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.kind = kind_of(cfg.observation)
        self._memory = self._goals = self._ids = None
        self._previous = None      # assigning kinds: each robot's choice of the step before ([..., K], -1 none)
        self._nearest_goals = []   # each world's goal candidates, kept from step to step (NearestPoints)

    @property
    def remembers(self) -> bool:
        return self.kind.remembers

    def reset(self, env_ids=None) -> None:
        """Forget everything, or (env_ids, a batch's indices) the memory of those worlds."""
        if env_ids is None or self._memory is None:
            self._memory = self._goals = self._ids = self._previous = None
            self._nearest_goals = []
        else:
            self._memory[env_ids] = False
            if self._previous is not None:
                self._previous[to_numpy(env_ids)] = -1

    def observe(self, pos, vel, goals, *, env_ids=None, robot_ids=None, members=None, goal_dist=None,
                robot_dist=None, method: str = "auto", block_entries: int = DENSE_LIMIT):
        """Observations [..., K, world_obs_dim(cfg)] (observe_world's), remembering for the next call.

        env_ids: pos, vel and goals are those worlds of the batch observed before (the vec env resetting a
        few). robot_ids: which robots the K rows are (a bridge that tracks some of them); another set forgets.
        members [..., K] bool (assigning kinds; None: all): the robots whose policies steer them, the only ones
        the neighbourhood assignment plans goals for (lgpf_sim.world.assignment); the others are obstacles."""
        if not self.remembers:
            return observe_world(pos, vel, goals, self.cfg, goal_dist=goal_dist, robot_dist=robot_dist,
                                 method=method, block_entries=block_entries)
        from .sensed_observation import observe_sensed_indexed, remember_held, sensed_search
        cfg, shape = self.cfg, (*pos.shape[:-1], goals.shape[-2])
        memory, previous = self._recall(goals, robot_ids, env_ids, shape)
        if goal_dist is None and robot_dist is None and sensed_search(_sensed_method(method), pos, goals) == "kdtree":
            obs, held = observe_sensed_indexed(
                pos, vel, goals, cfg.k_nearest, radius=cfg.radius, half_width=cfg.half_width,
                sensing_radius=cfg.sensing_radius, velocities=self.kind.velocities, claims=self.kind.claims,
                memory=memory, remember=True, nearest_goals=self._nearest_goals if env_ids is None else None)
        else:
            goal_dist, robot_dist = distances(pos, goals, goal_dist, robot_dist)
            held = remember_held(memory, goal_dist, robot_dist, cfg.radius, cfg.sensing_radius)
            world = cfg.replace(observation="sensed_memory") if self.kind.assigns else cfg
            obs = observe_world(pos, vel, goals, world, goal_dist=goal_dist, robot_dist=robot_dist, held=held)
        choices = None
        if self.kind.assigns:     # the free-goal slot from the assignment, each robot's choice kept for the next
            obs, choices = assigned_slot(obs, pos, goals, held, cfg, previous, members)
        self._store(held, goals, robot_ids, env_ids, choices)
        return obs

    def _recall(self, goals, robot_ids, env_ids, shape):
        """(memory, previous choices) of the worlds observed: the memory False and the choices -1 where their goals
        changed; (None, None) if nothing applies (previous is None for the kinds that do not assign)."""
        if self._memory is None:
            return None, None
        if env_ids is None:
            if tuple(self._memory.shape) != shape or not _same_ids(self._ids, robot_ids):
                return None, None
            memory, before, previous = self._memory, self._goals, self._previous
        else:
            memory, before = self._memory[env_ids], self._goals[env_ids]
            previous = None if self._previous is None else self._previous[to_numpy(env_ids)]
        if tuple(before.shape) != tuple(goals.shape):
            return None, None
        same = (before == goals).all(-1).all(-1)
        if bool(same.all()):
            return memory, previous
        if previous is not None:
            previous = np.where(to_numpy(same)[..., None], previous, -1)
        return memory & same[..., None, None], previous

    def _store(self, held, goals, robot_ids, env_ids, choices=None):
        copy = copy_of(goals)
        if env_ids is None:
            self._memory, self._goals, self._previous = held, copy, choices
            self._ids = None if robot_ids is None else list(robot_ids)
        elif self._memory is not None:
            self._memory[env_ids] = held
            self._goals[env_ids] = copy
            if choices is not None and self._previous is not None:
                self._previous[to_numpy(env_ids)] = choices


def _same_ids(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and list(a) == list(b))
