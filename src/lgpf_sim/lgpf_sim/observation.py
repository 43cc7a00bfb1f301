"""The robots' local observation (paper IV-D), one implementation for numpy and torch.

Layout per robot, D = 4 + 4k: own velocity (2), own position (2), goal - own position for the k
nearest goals (2k, nearest first), other - own position for the k nearest other robots (2k, nearest
first). Nearest is true Euclidean distance; slots beyond the number of goals or other robots are
zero. Batched over leading dimensions; a single robot team is a batch of one ([K, 2] inputs).
"""
from __future__ import annotations

import numpy as np

from .array_backend import (concat, eye_mask_inf, gather_points, is_torch, pairwise_distances,
                            smallest_k, zeros_like_shape)

# Above this many robot-goal distance entries per call the torch path works in chunks of robots and
# the numpy path uses a KD-tree, so K = 1000 does not build huge dense matrices.
DENSE_LIMIT = 1 << 22


def obs_dim(k: int) -> int:
    """Length of one robot's observation for k nearest goals and k nearest robots."""
    return 4 + 4 * k


def _nearest_relative(points, pos, dist, k, exclude_self):
    """Relative positions [..., K, k, 2] of the k nearest points to each robot, zero padded."""
    n_points = points.shape[-2]
    available = n_points - 1 if exclude_self else n_points
    take = min(k, max(available, 0))
    lead = pos.shape[:-1]
    if take == 0:
        return zeros_like_shape(pos, (*lead, k, 2))
    if exclude_self:
        dist = dist + eye_mask_inf(dist, n_points)
    index = smallest_k(dist, take)
    rel = gather_points(points, index) - pos[..., :, None, :]
    if take < k:
        rel = concat([rel, zeros_like_shape(pos, (*lead, k - take, 2))], axis=-2)
    return rel


def _nearest_relative_kdtree(points, pos, k, exclude_self):
    """numpy KD-tree path of _nearest_relative for large K (loops over the batch only)."""
    from scipy.spatial import cKDTree

    lead = pos.shape[:-2]
    n_robots, n_points = pos.shape[-2], points.shape[-2]
    available = n_points - 1 if exclude_self else n_points
    take = min(k, max(available, 0))
    out = np.zeros((*lead, n_robots, k, 2), dtype=pos.dtype)
    if take == 0:
        return out
    flat_pos = pos.reshape(-1, n_robots, 2)
    flat_points = np.broadcast_to(points, (*lead, n_points, 2)).reshape(-1, n_points, 2)
    flat_out = out.reshape(-1, n_robots, k, 2)
    query = take + 1 if exclude_self else take
    for b in range(flat_pos.shape[0]):
        _, index = cKDTree(flat_points[b]).query(flat_pos[b], k=query)
        index = index.reshape(n_robots, query)
        if exclude_self:
            # drop each robot's own index (normally first; not first only on exact ties)
            own = np.arange(n_robots)[:, None]
            keep = index != own
            keep[keep.sum(axis=1) > take, -1] = False
            index = index[keep].reshape(n_robots, take)
        flat_out[b, :, :take] = flat_points[b][index] - flat_pos[b][:, None, :]
    return out


def _nearest_relative_chunked(points, pos, k, exclude_self, chunk):
    """torch path of _nearest_relative for large K: dense distances, a chunk of robots at a time."""
    parts = []
    n_robots = pos.shape[-2]
    for start in range(0, n_robots, chunk):
        stop = min(start + chunk, n_robots)
        pos_chunk = pos[..., start:stop, :]
        dist = pairwise_distances(pos_chunk, points)
        n_points = points.shape[-2]
        available = n_points - 1 if exclude_self else n_points
        take = min(k, max(available, 0))
        if take == 0:
            parts.append(zeros_like_shape(pos, (*pos_chunk.shape[:-1], k, 2)))
            continue
        if exclude_self:
            import torch
            rows = torch.arange(start, stop, device=pos.device)
            dist[..., torch.arange(stop - start, device=pos.device), rows] = float("inf")
        index = smallest_k(dist, take)
        rel = gather_points(points, index) - pos_chunk[..., :, None, :]
        if take < k:
            rel = concat([rel, zeros_like_shape(pos, (*pos_chunk.shape[:-1], k - take, 2))], axis=-2)
        parts.append(rel)
    return concat(parts, axis=-3)


def nearest_relative(points, pos, k: int, exclude_self: bool, dist=None):
    """Relative positions [..., K, k, 2] of each robot's k nearest points, nearest first.

    points [..., M, 2] are goals (exclude_self False) or the robots themselves (exclude_self True).
    dist, when given, is the precomputed [..., K, M] distance matrix (the vec env reuses it).
    """
    if dist is not None:
        return _nearest_relative(points, pos, dist, k, exclude_self)
    batch = int(np.prod(pos.shape[:-2], dtype=np.int64)) if pos.ndim > 2 else 1
    entries = batch * pos.shape[-2] * points.shape[-2]
    if entries <= DENSE_LIMIT:
        return _nearest_relative(points, pos, pairwise_distances(pos, points), k, exclude_self)
    if is_torch(pos):
        chunk = max(1, DENSE_LIMIT // max(1, batch * points.shape[-2]))
        return _nearest_relative_chunked(points, pos, k, exclude_self, chunk)
    return _nearest_relative_kdtree(points, pos, k, exclude_self)


def observe(pos, vel, goals, k: int, *, goal_dist=None, robot_dist=None):
    """Observations [..., K, 4 + 4k] of every robot.

    pos, vel [..., K, 2]; goals [..., G, 2]. goal_dist [..., K, G] and robot_dist [..., K, K] may
    be passed when already computed (they must be Euclidean distances of these very positions).
    """
    if pos.shape[-1] != 2 or vel.shape != pos.shape or goals.shape[-1] != 2:
        raise ValueError(f"observe expects pos and vel [..., K, 2] and goals [..., G, 2]; got pos "
                         f"{tuple(pos.shape)}, vel {tuple(vel.shape)}, goals {tuple(goals.shape)}")
    if k < 0:
        raise ValueError(f"k must be >= 0, got {k}")
    lead = pos.shape[:-1]
    goal_rel = nearest_relative(goals, pos, k, exclude_self=False, dist=goal_dist)
    robot_rel = nearest_relative(pos, pos, k, exclude_self=True, dist=robot_dist)
    return concat([vel, pos, goal_rel.reshape(*lead, 2 * k), robot_rel.reshape(*lead, 2 * k)], axis=-1)
