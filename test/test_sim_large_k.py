"""The spatial-index path of every neighbourhood search (array_backend.use_index: above DENSE_MAX_K robots)
against the dense path, on random worlds at sizes where both run: the sensed observations with held goals,
memory and claims, the paper observation, the vec env's step, the reward, the metrics and the shield."""
import numpy as np
import pytest
import torch

from lgpf_sim.world import array_backend, metrics
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.observation import WorldObserver, observe
from lgpf_sim.world.reward import formation_reward
from lgpf_sim.world.sampling import poisson_disc
from lgpf_sim.world.sensed_observation import observe_sensed, observe_sensed_indexed, remember_held
from lgpf_sim.world.team_terms import team_terms
from lgpf_sim.world.vec_env import VecFormationEnv

R = 0.15


def world(k, g, seed, seated=0.5, spread=None):
    """Random robots and goals at K = 30's density, a share of the robots seated on goals."""
    rng = np.random.default_rng(seed)
    hw = 3.0 * np.sqrt(max(k, g) / 30) if spread is None else spread
    goals = poisson_disc(g, 4.5 * R, hw, rng)
    pos = rng.uniform(-hw, hw, (k, 2))
    on = rng.random(k) < seated
    pos[on] = goals[rng.integers(g, size=int(on.sum()))] + rng.normal(0, 0.05, (int(on.sum()), 2))
    return pos, rng.normal(0, 0.3, (k, 2)), goals, hw


@pytest.mark.parametrize("k, g, sensing, seed", [(220, 220, 4.0, 0), (200, 170, 1.5, 1), (160, 240, 2.5, 2),
                                                 (3, 2, 1.5, 3), (1, 4, 1.5, 4), (40, 40, np.inf, 5)])
@pytest.mark.parametrize("claims", [False, True])
def test_the_indexed_sensed_observation_is_the_dense_one(k, g, sensing, seed, claims):
    pos, vel, goals, hw = world(k, g, seed)
    kw = dict(radius=R, half_width=hw, sensing_radius=sensing, velocities=True, claims=claims)
    dense = observe_sensed(pos, vel, goals, 5, method="dense", **kw)
    np.testing.assert_array_equal(observe_sensed(pos, vel, goals, 5, method="kdtree", **kw), dense)
    tensors = [torch.from_numpy(a) for a in (pos, vel, goals)]
    np.testing.assert_allclose(observe_sensed(*tensors, 5, method="kdtree", **kw).numpy(), dense, atol=1e-12)
    if k > 10:   # the cases the test is about: goals held, robots sensed, claims made
        layout = {"held": slice(4 + 10, 4 + 15), "present": slice(4 + 25, 4 + 30)}
        assert dense[:, layout["held"]].any() and dense[:, layout["present"]].any()


def test_auto_takes_the_index_above_dense_max_k_and_a_batch_is_its_worlds():
    pos, vel, goals, hw = world(200, 200, 7)
    assert array_backend.use_index(200, 200) and not array_backend.use_index(array_backend.DENSE_MAX_K,
                                                                              array_backend.DENSE_MAX_K)
    kw = dict(radius=R, half_width=hw, sensing_radius=4.0, velocities=True, claims=True)
    batch = np.stack([pos, pos[::-1]]), np.stack([vel, vel[::-1]]), np.stack([goals, goals])
    auto = observe_sensed(*batch, 5, **kw)
    np.testing.assert_array_equal(auto, observe_sensed(*batch, 5, method="dense", **kw))
    np.testing.assert_array_equal(auto[1], observe_sensed(pos[::-1], vel[::-1], goals, 5, **kw))


def test_indexed_memory_is_remember_held_step_after_step():
    """WorldObserver on the index and on dense distances: the same memory and observations as robots move."""
    rng = np.random.default_rng(11)
    pos, vel, goals, hw = world(200, 200, 11, seated=0.8)
    cfg = WorldConfig(observation="sensed_claims", sensing_radius=2.0, half_width=hw)
    dense, indexed = WorldObserver(cfg), WorldObserver(cfg)
    memory = None
    forgotten = 0
    for step in range(8):
        pos = pos + rng.normal(0, 0.4, pos.shape) * (step > 0)
        a = dense.observe(pos, vel, goals, method="dense")
        b = indexed.observe(pos, vel, goals, method="kdtree")
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(dense._memory, indexed._memory)
        gd = array_backend.pairwise_distances(pos, goals)
        rd = array_backend.pairwise_distances(pos, pos) + np.diag(np.full(len(pos), np.inf))
        expected = remember_held(memory, gd, rd, cfg.radius, cfg.sensing_radius)
        _, held = observe_sensed_indexed(pos, vel, goals, 5, radius=cfg.radius, half_width=hw,
                                         sensing_radius=cfg.sensing_radius, memory=memory, remember=True)
        np.testing.assert_array_equal(held, expected)
        if memory is not None:
            forgotten += int((memory & ~expected).any())
        memory = expected
    assert forgotten   # goals were seen free again, so forgetting was compared too


def test_the_paper_observation_reward_and_vec_env_agree_on_both_paths():
    pos, vel, goals, hw = world(200, 200, 13)
    np.testing.assert_array_equal(observe(pos, vel, goals, 5, method="kdtree"), observe(pos, vel, goals, 5,
                                                                                         method="dense"))
    close = pos.copy()       # and with pairs within 2R
    close[1], close[3] = close[0] + [0.25, 0.0], close[2] + [0.0, 0.1]
    for p in (pos, close):
        indexed, dense = team_terms(p, goals, R, method="kdtree"), team_terms(p, goals, R, method="dense")
        np.testing.assert_array_equal(indexed.nearest, dense.nearest)
        assert indexed.within == dense.within and indexed.colliding == dense.colliding
        assert formation_reward(p, goals, R) == formation_reward(p, goals, R, method="dense")   # auto: the index
    assert team_terms(close, goals, R).within >= 2    # the pairs placed within 2R count
    cfg = WorldConfig(observation="sensed_claims", sensing_radius=4.0, half_width=hw, episode_steps=3)
    actions = torch.rand(2, 200, 5, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    envs = [VecFormationEnv(2, 200, cfg, seed=4, dtype=torch.float64, step_path=p, pool_size=4)
            for p in ("dense", "kdtree")]
    assert VecFormationEnv(1, 200, cfg, seed=4, pool_size=2).step_path == "kdtree"    # auto above DENSE_MAX_K
    torch.testing.assert_close(envs[0].reset(), envs[1].reset())
    for _ in range(4):   # across an auto-reset
        a, b = (e.step(actions) for e in envs)
        for x, y in zip(a[:3], b[:3]):
            torch.testing.assert_close(x, y)
        for key in ("completion", "collisions"):
            torch.testing.assert_close(a[3][key], b[3][key])


def brute_close_pairs(p, radius):
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    i, j = np.triu_indices(len(p), 1)
    keep = d[i, j] < 2 * radius
    return np.column_stack([i[keep], j[keep]])


def test_metrics_on_the_index_match_brute_force():
    rng = np.random.default_rng(17)
    k = 260
    traj = rng.uniform(-5, 5, (4, k, 2))
    traj[:, 1] = traj[:, 0] + [2 * R, 0.0]          # exactly 2R: no collision
    traj[:, 3] = traj[:, 2] + [0.1, 0.2]            # a collision every step
    goals = traj[-1, :200] + rng.normal(0, 0.1, (200, 2))
    assert array_backend.use_index(k, k)
    for step in traj:
        np.testing.assert_array_equal(metrics.colliding_pairs(step, R), brute_close_pairs(step, R))
    d = np.linalg.norm(traj[:, :, None] - traj[:, None], axis=-1) + np.diag(np.full(k, np.inf))
    np.testing.assert_array_equal(metrics.nearest_other_distances(traj), d.min(axis=2))
    covered = np.linalg.norm(goals[:, None] - traj[-1][None], axis=-1).min(axis=1) < R
    np.testing.assert_array_equal(metrics.goals_covered(traj[-1], goals, R), covered)
    assert metrics.collisions(traj, R) == sum(len(brute_close_pairs(s, R)) for s in traj) >= 4
    record = metrics.FormationRecord(goals, R)
    for step in traj:
        record.add(step)
    assert record.summary()["collisions"] == metrics.collisions(traj, R)


def test_the_shield_finds_the_same_neighbours_at_large_k():
    """The shield's neighbour sets come from the index: its answer equals filter_one's (all neighbours scanned)."""
    from lgpf_sim.safety.shield import SafetyShield
    rng = np.random.default_rng(19)
    k = 300
    cfg = WorldConfig(half_width=3.0 * np.sqrt(k / 30))
    pos = poisson_disc(k, 0.4, cfg.half_width, rng)
    vel = rng.normal(0, 0.5, (k, 2))
    u = rng.uniform(-1, 1, (k, 2))
    shield = SafetyShield(cfg)
    safe = shield.filter(pos, vel, u)
    assert shield.stats["robots_changed"] > 0
    for i in rng.choice(k, 25, replace=False):
        others = np.arange(k) != i
        one = shield.filter_one(pos[i], vel[i], u[i], pos[others], vel[others])
        np.testing.assert_array_equal(safe[i], one)
