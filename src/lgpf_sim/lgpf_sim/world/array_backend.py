"""The array operations the world model needs, for numpy arrays and torch tensors alike, and the one
home of its neighbour searches.

The dynamics, observations, team terms and reward are written once against these helpers, so training (torch)
and the nodes (numpy) run the same code; the other modules of lgpf_sim.world hold no numpy/torch shim of their own.

A neighbour search (who is within r of whom, the k nearest, each goal's nearest robot) runs one of three ways
(``search_method``): dense distance matrices for small worlds; a spatial index (scipy's cKDTree), world by world
on numpy, O(K log K) per world instead of O(K^2); or, for torch tensors on CUDA, dense distance rows a block of
robots at a time (``distance_blocks``). The indexed helpers return every distance recomputed with
``point_distances``, the formula of ``pairwise_distances``, so every way compares and orders the same numbers.
"""
from __future__ import annotations

import sys

import numpy as np


class _LazyTorch:
    """torch, imported on first use: the nodes and the bridge run on numpy alone and should not pay
    torch's start-up time and memory. An array can only be a tensor once torch has been imported."""

    def __getattr__(self, name):
        import torch
        return getattr(torch, name)


torch = _LazyTorch()


def is_torch(x) -> bool:
    loaded = sys.modules.get("torch")
    return loaded is not None and isinstance(x, loaded.Tensor)


def pairwise_distances(a, b):
    """Euclidean distances [..., N, M] between points a [..., N, 2] and b [..., M, 2].

    Computed from the coordinate differences rather than the |a|^2 + |b|^2 - 2ab expansion, so that
    numpy and torch agree to rounding and near-ties order the same way.
    """
    if is_torch(a):
        # the non-mm path of cdist is the difference form, without materialising [N, M, 2]
        return torch.cdist(a, b, compute_mode="donot_use_mm_for_euclid_dist")
    diff = a[..., :, None, :] - b[..., None, :, :]
    return np.sqrt(np.einsum("...ij,...ij->...i", diff, diff).reshape(diff.shape[:-1]))


DENSE_LIMIT = 1 << 22
"""Most distance entries (batch x rows x columns) a dense neighbour search builds at once."""

DENSE_MAX_K = 150
"""Largest K of one world whose distance-matrix searches (the paper observation, the team terms) stay dense;
above it they use the spatial index (the crossover: benchmarks/results/bench_large_k.txt)."""

SENSED_DENSE_MAX_K = 50
"""The same for the sensed observations, whose dense path also builds [K, K] sensing and [K, K, G] claim arrays
(bench_large_k.txt)."""

METHODS = ("auto", "dense", "kdtree", "blocks")
"""How a neighbour search runs (search_method)."""


def use_index(n_rows: int, n_points: int, batch: int = 1, max_k: int = DENSE_MAX_K) -> bool:
    """Whether a neighbour search of n_rows points against n_points points, in `batch` worlds, takes the
    spatial index: a world of more than max_k points, or more than DENSE_LIMIT distances in all."""
    return max(n_rows, n_points) > max_k or batch * n_rows * n_points > DENSE_LIMIT


def device_type(x) -> str:
    """'cpu' for numpy arrays and CPU tensors, else the tensor's device type ('cuda')."""
    return x.device.type if is_torch(x) else "cpu"


def search_method(method: str, pos, goals, *, max_k: int = DENSE_MAX_K, blocks: bool = True) -> str:
    """The search that method asks for, for robots pos [..., K, 2] and goals [..., G, 2]: 'dense', 'kdtree' or
    'blocks' (torch tensors only) as given; 'auto': dense unless use_index(K, max(K, G), batches, max_k) says
    otherwise, beyond that 'blocks' for tensors on CUDA (where the caller has a blocks path: blocks) and 'kdtree'
    elsewhere. ValueError for any other method."""
    if method not in METHODS or (method == "blocks" and not blocks):
        known = METHODS if blocks else tuple(m for m in METHODS if m != "blocks")
        raise ValueError(f"method must be one of {', '.join(known)}, got {method!r}")
    if method == "blocks" and not is_torch(pos):
        raise ValueError("the blocks method works on torch tensors; numpy arrays use kdtree")
    if method != "auto":
        return method
    if not use_index(pos.shape[-2], max(pos.shape[-2], goals.shape[-2]), batch_size(pos), max_k):
        return "dense"
    return "blocks" if blocks and device_type(pos) != "cpu" else "kdtree"


def batch_size(points) -> int:
    """How many worlds a batch of points [..., N, 2] holds (1 for one world)."""
    return int(np.prod(points.shape[:-2], dtype=np.int64))


def row_chunk(batch: int, n_points: int, block_entries: int = DENSE_LIMIT) -> int:
    """How many rows of n_points distances, in `batch` worlds, fit in block_entries entries at once."""
    return max(1, block_entries // max(1, batch * n_points))


def mask_own_entries(robot_dist_rows, first_row: int):
    """Each robot's distance to itself set to +inf, in place, in a block of rows [..., rows, K] of a robot
    distance matrix whose first row is robot first_row; returns the block."""
    if is_torch(robot_dist_rows):   # the entries (i, first_row + i) are the block's diagonal at that offset
        robot_dist_rows.diagonal(first_row, -2, -1).fill_(float("inf"))
    else:
        local = np.arange(robot_dist_rows.shape[-2])
        robot_dist_rows[..., local, local + first_row] = np.inf
    return robot_dist_rows


def distances(pos, goals, goal_dist=None, robot_dist=None):
    """(goal_dist [..., K, G], robot_dist [..., K, K] with +inf on the diagonal: a robot is not its own
    neighbour) of robots pos [..., K, 2] and goals [..., G, 2]. Either may be given, already computed (distances
    of these very positions): a given robot_dist gets its +inf diagonal in a copy."""
    goal_dist = pairwise_distances(pos, goals) if goal_dist is None else goal_dist
    robot_dist = (mask_own_entries(pairwise_distances(pos, pos), 0) if robot_dist is None
                  else robot_dist + eye_mask_inf(robot_dist, robot_dist.shape[-1]))
    return goal_dist, robot_dist


def distance_blocks(pos, goals, block_entries: int = DENSE_LIMIT):
    """distances() a block of robots at a time, without [..., K, K]: yields (rows, goal_dist [..., n, G],
    robot_dist [..., n, K]) for consecutive slices rows of the robots, about block_entries distances each."""
    k = pos.shape[-2]
    chunk = row_chunk(batch_size(pos), max(k, goals.shape[-2]), block_entries)
    for start in range(0, k, chunk):
        rows = slice(start, start + chunk)
        yield (rows, pairwise_distances(pos[..., rows, :], goals),
               mask_own_entries(pairwise_distances(pos[..., rows, :], pos), start))


def to_numpy(x):
    """A numpy view (or copy, off the CPU) of an array or tensor; the indexed searches run on numpy."""
    return x.detach().cpu().numpy() if is_torch(x) else np.asarray(x)


def like(values, ref):
    """numpy values as the type (numpy or a tensor on ref's device) of ref, in their own shape (0-d stays 0-d)."""
    if not is_torch(ref):
        return values
    values = np.asarray(values)
    return torch.from_numpy(values if values.flags.c_contiguous else np.ascontiguousarray(values)).to(ref.device)


def point_distances(a, b):
    """Euclidean distances [N] between matching rows of a [N, 2] and b [N, 2] (numpy), computed exactly as
    pairwise_distances computes each entry."""
    x, y = a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]
    return np.sqrt(x * x + y * y)


def _tree(points):
    from scipy.spatial import cKDTree
    return cKDTree(points)


def _widen(r: float) -> float:
    """A search radius a little beyond r: the tree's own rounding never drops a pair the exact test keeps."""
    return r * (1 + 1e-9) + 1e-12 if np.isfinite(r) else r


def pairs_within(points, r: float, strict: bool = False, tree=None):
    """(i, j, d): the pairs i < j of points [N, 2] (numpy, one world) with d_ij <= r (strict: < r), each
    once, d their distances (point_distances)."""
    if len(points) < 2:
        return np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0, points.dtype)
    tree = _tree(points) if tree is None else tree
    found = tree.query_pairs(_widen(r), output_type="ndarray")
    i, j = found[:, 0].astype(np.intp, copy=False), found[:, 1].astype(np.intp, copy=False)
    # point_distances from the columns: gathering 1-D columns is cheaper than gathering rows
    x, y = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    dx, dy = x.take(i) - x.take(j), y.take(i) - y.take(j)
    d = np.sqrt(dx * dx + dy * dy)
    keep = d < r if strict else d <= r
    return i[keep], j[keep], d[keep]


def cross_pairs_within(a, b, r: float, strict: bool = False, tree_a=None, tree_b=None):
    """(ia, ib, d): every pair of a point of a [N, 2] and one of b [M, 2] (numpy, one world) with d <= r
    (strict: < r), d their distances (point_distances' near r, the tree's, equal to rounding, elsewhere)."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0, a.dtype)
    tree_a = _tree(a) if tree_a is None else tree_a
    tree_b = _tree(b) if tree_b is None else tree_b
    found = tree_a.sparse_distance_matrix(tree_b, _widen(r), output_type="ndarray")
    ia, ib = found["i"].astype(np.intp, copy=False), found["j"].astype(np.intp, copy=False)
    d = found["v"].astype(a.dtype)
    # the tree's distances differ from point_distances by rounding only: recomputed where that could matter
    near = np.flatnonzero(np.abs(d - r) <= 1e-9 * r + 1e-12) if np.isfinite(r) else np.zeros(0, np.intp)
    d[near] = point_distances(a[ia[near]], b[ib[near]])
    keep = d < r if strict else d <= r
    return ia[keep], ib[keep], d[keep]


def nearest_k(points, queries, k: int, exclude_self: bool = False, tree=None, upper: float = np.inf):
    """(index [N, k], distance [N, k]) of each query's k nearest points (numpy, one world), nearest first
    (equal distances: lower index first); missing slots (fewer points, or none within distance upper) have
    index len(points) and distance +inf. exclude_self: queries are the points themselves and each skips its
    own index."""
    n, m = len(queries), len(points)
    take = min(k, m - 1 if exclude_self else m)
    dtype = np.result_type(points.dtype, queries.dtype)
    if take <= 0 or n == 0:
        return np.full((n, k), m, dtype=np.intp), np.full((n, k), np.inf, dtype=dtype)
    tree = _tree(points) if tree is None else tree
    query = min(m, take + 1 if exclude_self else take)
    _, found = tree.query(queries, k=query, distance_upper_bound=_widen(upper))
    found = found.reshape(n, query).astype(np.intp, copy=False)
    if exclude_self:
        own = np.arange(n)
        if (found[:, 0] == own).all():   # each query's own index first: the usual case
            found = found[:, 1:]
        else:   # drop each query's own index (not first only on exact ties)
            keep = found != own[:, None]
            keep[keep.sum(axis=1) > take, -1] = False
            found = found[keep].reshape(n, take)
    missing = found >= m
    some_missing = bool(missing.any())
    d = _row_distances(queries, points, np.where(missing, 0, found) if some_missing else found)
    if np.isfinite(upper):
        missing |= d > upper
        some_missing = bool(missing.any())
    if some_missing:
        d[missing], found[missing] = np.inf, m
    _exact_order(found, d)
    if take == k:
        return found, d
    index, dist = np.full((n, k), m, dtype=np.intp), np.full((n, k), np.inf, dtype=dtype)
    index[:, :take], dist[:, :take] = found, d
    return index, dist


def _exact_order(found, d):
    """Rows of found [N, j] and their distances d [N, j], ordered by the tree's rounding, sorted in place where the
    exact distances disagree (nearest first, equal distances lower index first; only rows with a non-increasing
    step can disagree)."""
    a, b = d[:, :-1], d[:, 1:]
    rows = np.flatnonzero((b <= a).any(axis=1))
    if len(rows):
        fa, fb, da, db = found[rows, :-1], found[rows, 1:], a[rows], b[rows]
        rows = rows[((db < da) | ((db == da) & (fb < fa))).any(axis=1)]
    if len(rows):
        order = np.lexsort((found[rows], d[rows]), axis=-1)
        found[rows] = np.take_along_axis(found[rows], order, axis=-1)
        d[rows] = np.take_along_axis(d[rows], order, axis=-1)


class NearestPoints:
    """nearest_k(points, queries, k) call after call for fixed points and queries that move a little between calls
    (the goals and the robots of a world, step after step), the same numbers. A query's k nearest are looked up in
    the tree again only once it has moved half the gap between its k-th and (k + 1)-th nearest distances from where
    they were last looked up (less a margin for rounding): until then no other point can have come as near (the
    triangle inequality), so they are the same k points, their distances recomputed and ordered as nearest_k
    orders them. Each row of queries is its own query, whichever robot it is."""

    def __init__(self, points, k: int):
        self.points, self.k = np.array(points, copy=True), int(k)
        self.tree = _tree(self.points) if len(self.points) else None
        self._anchor = self._found = self._slack = None

    def matches(self, points, k: int) -> bool:
        """Whether this serves nearest_k(points, ., k)."""
        return k == self.k and points.shape == self.points.shape and np.array_equal(points, self.points)

    def query(self, queries):
        """(index [N, k], distance [N, k]): nearest_k(points, queries, k, tree=self.tree)."""
        n, m, k = len(queries), len(self.points), self.k
        if m <= k or n == 0 or k < 1:
            return nearest_k(self.points, queries, k, tree=self.tree)
        if self._anchor is None or len(self._anchor) != n or self._anchor.dtype != queries.dtype:
            self._anchor, self._found = np.zeros((n, 2), queries.dtype), np.zeros((n, k), np.intp)
            self._slack = np.full(n, -np.inf)
            stale = np.arange(n)
        else:
            moved = queries - self._anchor
            stale = np.flatnonzero(~(np.sqrt(moved[:, 0] * moved[:, 0] + moved[:, 1] * moved[:, 1]) < self._slack))
        if len(stale):
            self._look_up(queries, stale)
        found = self._found.copy()
        d = _row_distances(queries, self.points, found)
        _exact_order(found, d)
        return found, d

    def _look_up(self, queries, stale):
        """The k nearest of the queries stale, and how far each may move before they are looked up again."""
        k, at = self.k, queries[stale]
        dist, index = self.tree.query(at, k=k + 1)
        slack = 0.5 * (dist[:, k] - dist[:, k - 1]) - (1e-9 * dist[:, k] + 1e-12)
        found = index[:, :k].astype(np.intp)
        tight = np.flatnonzero(slack <= 0)      # a near tie at the k-th: nearest_k's own query decides
        if len(tight):
            found[tight] = self.tree.query(at[tight], k=k)[1].reshape(len(tight), k)
        self._anchor[stale], self._found[stale], self._slack[stale] = at, found, slack


def _row_distances(queries, points, index):
    """[N, j] point_distances from each query [N, 2] to the points [M, 2] of its row of index [N, j]."""
    complex_type = {np.dtype(np.float32): np.complex64, np.dtype(np.float64): np.complex128}.get(points.dtype)
    if complex_type is None or queries.dtype != points.dtype:
        near = points[index]                                         # [n, j, 2]
        x, y = queries[:, None, 0] - near[..., 0], queries[:, None, 1] - near[..., 1]
    else:   # each point one complex number: a 1-D take, one subtraction (the same differences)
        diff = np.ascontiguousarray(queries).view(complex_type) - np.ascontiguousarray(points).view(
            complex_type).reshape(-1).take(index)
        x, y = diff.real, diff.imag
    return np.sqrt(x * x + y * y)


def nearest_distance(points, queries, tree=None):
    """[N] distance from each query to its nearest point (numpy, one world; +inf without points)."""
    return nearest_k(points, queries, 1, tree=tree)[1][:, 0]


def count_pairs_within(points, r: float, strict: bool = False, tree=None) -> int:
    """How many pairs i < j of points [N, 2] (numpy, one world) lie within r (strict: closer than r)."""
    return len(pairs_within(points, r, strict, tree)[0])


def _smallest_k_float32(dist, k: int):
    """(index, unsure) of numpy float32 dist [..., M] (M < 2^31) in one integer partition. A non-negative float's
    bits, read as an integer, order as the float: each entry's key is its bits with the lowest ones replaced by its
    column, so the smallest keys are the smallest entries to within those bits, and the columns come back from the
    keys. index [..., k] smallest first; unsure [...]: the rows where that is not certain (a negative entry, or
    two of the k + 1 smallest equal but for those bits), which the caller takes from the reference."""
    m = dist.shape[-1]
    low = (1 << max(1, (m - 1).bit_length())) - 1
    keys = np.ascontiguousarray(dist).view(np.int32) & ~low
    keys |= np.arange(m, dtype=np.int32)
    first = min(k + 1, m)
    if first < m:
        keys.partition(first - 1, axis=-1)   # in place: keys is this call's own
    column = _sorted_columns([keys[..., j] for j in range(first)])
    unsure = column[0] < 0   # a negative float: its bits as an integer order backwards
    for a, b in zip(column[:-1], column[1:]):
        unsure |= (a ^ b) <= low   # equal but for the column bits
    return np.stack(column[:k], axis=-1) & low, unsure


def _sorted_columns(column):
    """The arrays column, each a column of rows, sorted row by row (entry-wise, smallest first): an odd-even
    transposition network of np.minimum / np.maximum for a few columns (numpy sorts short rows one by one)."""
    n = len(column)
    if n > 8:
        rows = np.sort(np.stack(column, axis=-1), axis=-1)
        return [rows[..., j] for j in range(n)]
    column = list(column)
    for turn in range(n):
        for j in range(turn % 2, n - 1, 2):
            a, b = column[j], column[j + 1]
            column[j], column[j + 1] = np.minimum(a, b), np.maximum(a, b)
    return column


def _smallest_k_reference(dist, k: int):
    if is_torch(dist):
        return torch.topk(dist, k, dim=-1, largest=False, sorted=True).indices
    if k < dist.shape[-1]:
        part = np.argpartition(dist, k - 1, axis=-1)[..., :k]
    else:
        part = np.broadcast_to(np.arange(dist.shape[-1]), dist.shape).copy()
    order = np.argsort(np.take_along_axis(dist, part, axis=-1), axis=-1, kind="stable")
    return np.take_along_axis(part, order, axis=-1)


def smallest_k(dist, k: int):
    """Indices [..., N, k] of the k smallest entries along the last axis, smallest first (equal entries: in the
    order of torch's topk for tensors, of numpy's stable argsort after argpartition for arrays)."""
    tensor = is_torch(dist)
    if k < 1 or dist.dtype != (torch.float32 if tensor else np.float32) or device_type(dist) != "cpu":
        return _smallest_k_reference(dist, k)
    # float32 on the CPU: one integer partition of the whole array (torch's topk sorts each short row apart, ~4x
    # slower); the rare rows it is unsure of are the reference's
    values = dist.detach().numpy() if tensor else dist
    index, unsure = _smallest_k_float32(values, k)
    rows = np.flatnonzero(unsure)
    if len(rows):
        flat_dist = dist.reshape(-1, dist.shape[-1])[torch.from_numpy(rows) if tensor else rows]
        reference = _smallest_k_reference(flat_dist, k)
        index.reshape(-1, k)[rows] = reference.numpy() if tensor else reference
    return torch.from_numpy(index) if tensor else index


def relative_points(points, index, pos):
    """points [..., M, 2] gathered by index [..., N, k], less pos [..., N, 2]: [..., N, k, 2] (gather_points(points,
    index) - pos[..., :, None, :], the same numbers)."""
    p, q, i = cpu_values(points), cpu_values(pos), cpu_values(index)
    complex_type = {np.dtype(np.float32): np.complex64, np.dtype(np.float64): np.complex128}.get(
        getattr(p, "dtype", None))
    if p is None or q is None or i is None or complex_type is None or q.dtype != p.dtype:
        return gather_points(points, index) - pos[..., :, None, :]
    # each point one complex number: a 1-D take of whole points, then one complex subtraction
    lead, m = i.shape[:-2], p.shape[-2]
    flat = np.ascontiguousarray(np.broadcast_to(p, (*lead, m, 2))).view(complex_type).reshape(-1)
    offsets = (np.arange(int(np.prod(lead, dtype=np.int64)), dtype=i.dtype) * m).reshape(*lead, 1, 1)
    out = flat.take(i + offsets)
    out -= np.ascontiguousarray(q).view(complex_type)
    return like(out.view(p.dtype).reshape(*i.shape, 2), points)


def gather_points(points, index):
    """points [..., M, 2] gathered by index [..., N, k] -> [..., N, k, 2]."""
    if is_torch(points):
        lead = index.shape[:-2]
        n, k = index.shape[-2:]
        m = points.shape[-2]
        flat = index.reshape(*lead, n * k, 1).expand(*lead, n * k, 2)
        return torch.gather(points.expand(*lead, m, 2), -2, flat).reshape(*lead, n, k, 2)
    return np.take_along_axis(points[..., None, :, :], index[..., None], axis=-2)


def concat(parts, axis=-1):
    if is_torch(parts[0]):
        return torch.cat(parts, dim=axis)
    return np.concatenate(parts, axis=axis)


def zeros_like_shape(ref, shape):
    if is_torch(ref):
        return torch.zeros(shape, dtype=ref.dtype, device=ref.device)
    return np.zeros(shape, dtype=ref.dtype)


def copy_of(x):
    """A copy of an array or tensor."""
    return x.clone() if is_torch(x) else np.array(x, copy=True)


def full_like(x, value):
    """An array of x's shape, type and dtype filled with value."""
    return torch.full_like(x, value) if is_torch(x) else np.full_like(x, value)


def cast_like(x, ref):
    """x (booleans, say) in ref's dtype."""
    return x.to(ref.dtype) if is_torch(x) else x.astype(ref.dtype)


def arange_like(n: int, ref):
    """0 .. n-1 as indices of ref's type (on ref's device)."""
    return torch.arange(n, device=ref.device) if is_torch(ref) else np.arange(n)


def where(mask, a, b):
    if is_torch(mask):
        return torch.where(mask, a, b)
    return np.where(mask, a, b)


def take(values, index):
    """values [..., N, M] gathered along the last axis by index [..., N, j] -> [..., N, j]."""
    if is_torch(values):
        return torch.gather(values, -1, index)
    return np.take_along_axis(values, index, axis=-1)


def pad(x, slots: int, axis: int):
    """x padded with zeros to `slots` entries along axis (counted from the end, -2 or -1)."""
    missing = slots - x.shape[axis]
    if missing <= 0:
        return x
    shape = list(x.shape)
    shape[axis] = missing
    return concat([x, zeros_like_shape(x, shape)], axis=axis)


def norm(x):
    """Euclidean norm along the last axis."""
    return x.norm(dim=-1) if is_torch(x) else np.linalg.norm(x, axis=-1)


def cpu_values(x):
    """numpy's view of x when numpy can compute with it (an array, or a CPU tensor outside autograd), else None:
    numpy's reductions over short rows run faster than torch's, on the same numbers."""
    if not is_torch(x):
        return x
    if x.device.type != "cpu" or x.requires_grad:
        return None
    try:
        return x.numpy()
    except (TypeError, RuntimeError):   # a dtype numpy lacks (bfloat16)
        return None


def amin(x, axis: int):
    """The smallest entry along axis."""
    values = cpu_values(x)
    if values is None:
        return x.amin(axis)
    return like(values.min(axis=axis), x)


def count_at_most(x, bound: float, strict: bool = False, axis=(-2, -1)):
    """How many entries along axis are <= bound (strict: < bound), as int64."""
    values = cpu_values(x)
    if values is None:
        return (x < bound if strict else x <= bound).sum(axis)
    return like(np.count_nonzero(values < bound if strict else values <= bound, axis=axis).astype(np.int64), x)


def minimum(a, b):
    """The entry-wise smaller of a and b."""
    return torch.minimum(a, b) if is_torch(a) else np.minimum(a, b)


def min_and_argmin(x):
    """(smallest entry, its index: the first of equal ones) along the last axis."""
    if is_torch(x):
        return x.min(-1)
    index = x.argmin(axis=-1)
    return np.take_along_axis(x, index[..., None], axis=-1)[..., 0], index


def any_along(x, axis: int, keepdims: bool = False):
    """Whether any entry along axis is True."""
    return x.any(axis, keepdim=keepdims) if is_torch(x) else x.any(axis=axis, keepdims=keepdims)


def softplus(x):
    """log(1 + exp(x)), without overflow."""
    return torch.nn.functional.softplus(x) if is_torch(x) else np.logaddexp(0.0, x)


_constants = {}


def constant_like(ref, key, make):
    """A cached constant array (built by make() as numpy) in the type, dtype and device of ref.

    Steps run millions of times; rebuilding small constant masks each call is measurable.
    """
    device = str(ref.device) if is_torch(ref) else "numpy"
    cache_key = (key, device, str(ref.dtype))
    value = _constants.get(cache_key)
    if value is None:
        value = make()
        value = (torch.as_tensor(value, dtype=ref.dtype, device=ref.device) if is_torch(ref)
                 else value.astype(ref.dtype))
        _constants[cache_key] = value
    return value


def eye_mask_inf(ref, n):
    """An [n, n] array of the reference's type with +inf on the diagonal and 0 elsewhere."""
    return constant_like(ref, ("eye_inf", n), lambda: np.diag(np.full(n, np.inf)))


def clip(x, low, high):
    if is_torch(x):
        return torch.clamp(x, low, high)
    return np.clip(x, low, high)
