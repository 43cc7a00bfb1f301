"""lgpf_sim.world.array_backend is the one home of the numpy/torch shims and of the search choice: the other world
modules that run on both never name torch, the search choice follows use_index, and the distance blocks are the
dense distances cut in rows."""
import io
import tokenize
from pathlib import Path

import numpy as np
import pytest
import torch

from lgpf_sim.world import array_backend as ab

WORLD = Path(ab.__file__).resolve().parent
TORCH_ONLY = {"array_backend.py", "vec_env.py", "gymnasium_env.py", "pettingzoo_env.py"}
"""array_backend itself, and the modules that are torch by design (the batched env and its RL adapters)."""


def test_no_world_module_that_runs_on_both_names_torch():
    offenders = {}
    for path in sorted(WORLD.glob("*.py")):
        if path.name in TORCH_ONLY:
            continue
        names = {t.string for t in tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
                 if t.type == tokenize.NAME}
        hit = names & {"torch", "is_torch"}
        if hit:
            offenders[path.name] = sorted(hit)
    assert not offenders, f"numpy/torch branches outside array_backend: {offenders}"


def test_search_method_takes_the_index_above_dense_max_k_and_checks_its_argument():
    small, large = np.zeros((ab.DENSE_MAX_K, 2)), np.zeros((ab.DENSE_MAX_K + 1, 2))
    assert ab.search_method("auto", small, small) == "dense"
    assert ab.search_method("auto", large, small) == ab.search_method("auto", small, large) == "kdtree"
    assert ab.search_method("auto", torch.zeros(ab.DENSE_MAX_K + 1, 2), small) == "kdtree"   # a CPU tensor
    assert ab.search_method("auto", np.zeros((60, 2)), np.zeros((60, 2)), max_k=ab.SENSED_DENSE_MAX_K) == "kdtree"
    many = np.zeros((2, 1500, 2))      # 2 x 1500 x 1500 distances: above DENSE_LIMIT in all
    assert ab.search_method("auto", many, many, max_k=10 ** 6) == "kdtree"
    assert ab.search_method("dense", large, large) == "dense"
    with pytest.raises(ValueError, match="blocks method works on torch"):
        ab.search_method("blocks", small, small)
    with pytest.raises(ValueError, match="method must be one of auto, dense, kdtree, got 'blocks'"):
        ab.search_method("blocks", torch.zeros(3, 2), torch.zeros(3, 2), blocks=False)
    with pytest.raises(ValueError, match="method must be one of"):
        ab.search_method("fast", small, small)


@pytest.mark.parametrize("to", [np.asarray, torch.from_numpy])
def test_distance_blocks_are_the_dense_distances_in_rows(to):
    rng = np.random.default_rng(0)
    pos, goals = to(rng.uniform(-2, 2, (3, 23, 2))), to(rng.uniform(-2, 2, (3, 17, 2)))
    goal_dist, robot_dist = ab.distances(pos, goals)
    assert (ab.to_numpy(robot_dist)[:, np.arange(23), np.arange(23)] == np.inf).all()
    blocks = list(ab.distance_blocks(pos, goals, block_entries=3 * 23 * 4))    # 4 rows a block
    assert len(blocks) == 6 and [b[0].start for b in blocks] == [0, 4, 8, 12, 16, 20]
    assert np.array_equal(np.concatenate([ab.to_numpy(b[1]) for b in blocks], axis=1), ab.to_numpy(goal_dist))
    assert np.array_equal(np.concatenate([ab.to_numpy(b[2]) for b in blocks], axis=1), ab.to_numpy(robot_dist))
    # a given robot matrix gets its +inf diagonal in a copy
    given = ab.pairwise_distances(pos, pos)
    _, masked = ab.distances(pos, goals, robot_dist=given)
    assert np.array_equal(ab.to_numpy(masked), ab.to_numpy(robot_dist))
    assert (ab.to_numpy(given)[:, np.arange(23), np.arange(23)] == 0).all()


def test_like_keeps_the_shape_of_zero_d_values():
    ref = torch.zeros(2)
    assert ab.like(np.int64(3), ref).shape == () and ab.like(np.zeros((2, 0)), ref).shape == (2, 0)
    assert ab.like(np.arange(6).reshape(2, 3).T, ref).tolist() == [[0, 3], [1, 4], [2, 5]]   # not contiguous


def _float32_rows(rng):
    """Rows that make selection hard: few distinct values (exact ties), +inf, negatives, -0.0 next to 0.0 and
    neighbours one bit apart (equal but for the bits a float32 key gives up to the column)."""
    base = rng.integers(0, 4, (200, 33)).astype(np.float32)
    base[rng.random(base.shape) < 0.2] = np.inf
    base[:20] *= -1
    base[20:40, ::2] = -0.0
    base[40:60] = np.nextafter(np.float32(1), np.float32(2)) * np.float32(1) + rng.integers(0, 3, (20, 33))
    base[60:80] = np.float32(1) + np.float32(2 ** -23) * rng.integers(0, 40, (20, 33))
    return np.concatenate([base, rng.uniform(0, 5, (300, 33)).astype(np.float32)])


@pytest.mark.parametrize("columns", [1, 2, 30, 33])
def test_smallest_k_is_the_reference_selection_on_float32_ties_and_signs(columns):
    rng = np.random.default_rng(3)
    rows = _float32_rows(rng)[:, :columns].reshape(5, 100, columns)
    for k in sorted({1, 2, 5, min(9, columns), columns}):
        if k > columns:
            continue
        assert np.array_equal(ab.smallest_k(rows, k), ab._smallest_k_reference(rows, k)), k
        tensor = torch.from_numpy(rows)
        assert torch.equal(ab.smallest_k(tensor, k), torch.topk(tensor, k, dim=-1, largest=False).indices), k


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("to", [np.asarray, torch.from_numpy])
def test_relative_points_are_the_gathered_points_less_pos(dtype, to):
    rng = np.random.default_rng(4)
    points = to(rng.uniform(-3, 3, (4, 3, 11, 2)).astype(dtype))
    pos = to(rng.uniform(-3, 3, (4, 3, 7, 2)).astype(dtype))
    index = to(rng.integers(0, 11, (4, 3, 7, 5)))
    expected = ab.gather_points(points, index) - pos[..., :, None, :]
    got = ab.relative_points(points, index, pos)
    assert type(got) is type(expected) and np.array_equal(ab.to_numpy(got), ab.to_numpy(expected))
    one = ab.relative_points(points[0, 0], index[0, 0], pos[0, 0])    # one world, no leading dimensions
    assert np.array_equal(ab.to_numpy(one), ab.to_numpy(expected[0, 0]))


def test_count_at_most_and_amin_are_torchs_on_tensors():
    values = torch.from_numpy(np.random.default_rng(5).integers(0, 5, (6, 8, 9)).astype(np.float32))
    for strict in (False, True):
        expected = (values < 2 if strict else values <= 2).sum((-2, -1))
        got = ab.count_at_most(values, 2.0, strict=strict)
        assert got.dtype == expected.dtype and torch.equal(got, expected)
    assert torch.equal(ab.amin(values, -2), values.amin(-2))
    grad = values.clone().requires_grad_()   # inside autograd: torch's own reduction, which keeps the graph
    assert ab.amin(grad, -1).requires_grad


def test_nearest_points_is_nearest_k_step_after_step():
    rng = np.random.default_rng(6)
    goals = np.round(rng.uniform(-5, 5, (300, 2)), 1)          # a grid of 0.1: many equal distances
    queries = np.round(rng.uniform(-5, 5, (200, 2)), 1)
    index = ab.NearestPoints(goals, 8)
    for step in range(40):
        got, expected = index.query(queries), ab.nearest_k(goals, queries, 8, tree=index.tree)
        assert np.array_equal(got[0], expected[0]) and np.array_equal(got[1], expected[1]), step
        queries = queries + rng.normal(0, 0.02, queries.shape)
        queries[step % 7::7] += rng.uniform(-2, 2, (len(queries[step % 7::7]), 2))   # some jump far
        if step == 20:
            queries = np.round(queries, 1)                    # back on the grid: ties again
    assert index.matches(goals, 8) and not index.matches(goals + 1, 8) and not index.matches(goals, 5)
    few = ab.NearestPoints(goals[:5], 8)                      # fewer points than k: nearest_k's missing slots
    assert np.array_equal(few.query(queries)[0], ab.nearest_k(goals[:5], queries, 8)[0])
