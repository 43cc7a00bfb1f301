"""lgpf_sim.safety.vacancy: goal depths from the goal set alone, and the vacancy walk that lets a free robot
fill a goal enclosed by seated robots when the shield keeps it out of the crowd."""
import numpy as np
import pytest
from scipy.sparse import csr_matrix

from lgpf_sim.node.sim_world import SimWorld
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.safety.shield import SafetyShield
from lgpf_sim.safety.vacancy import VacancyWalk, goal_graph, hops_to
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.metrics import completion_rate

CFG = WorldConfig()
R = CFG.radius
SPACING = 4.18 * R          # the K = 1000 star's fill spacing: two seated robots leave no gap the shield passes


def hex_block(rings: int) -> np.ndarray:
    """A hexagonal patch of goals SPACING apart, `rings` rings round the centre goal (index 0)."""
    pts = [(a, b) for a in range(-rings, rings + 1) for b in range(-rings, rings + 1) if abs(a + b) <= rings]
    pts.sort(key=lambda ab: (abs(ab[0]) + abs(ab[1]) + abs(ab[0] + ab[1]), ab))
    a, b = np.array(pts, dtype=float).T
    return SPACING * np.stack([a + 0.5 * b, np.sqrt(3) / 2 * b], axis=1)


def test_frontier_hops_count_neighbour_hops_from_the_goals_a_free_robot_stands_by():
    goals = hex_block(3)
    pairs, reach = goal_graph(goals)
    assert reach == pytest.approx(1.5 * SPACING) and len(pairs) == 90    # a hex patch of 3 rings: 90 neighbour pairs
    graph = csr_matrix((np.ones(2 * len(pairs)), (np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]])),
                       shape=(len(goals), len(goals)))
    a = np.rint(goals[:, 0] / SPACING - goals[:, 1] / (np.sqrt(3) * SPACING)).astype(int)
    b = np.rint(2 * goals[:, 1] / (np.sqrt(3) * SPACING)).astype(int)
    ring = (np.abs(a) + np.abs(b) + np.abs(a + b)) // 2
    assert np.array_equal(hops_to(graph, [0], len(goals)), ring)          # from the centre: the ring number
    assert np.isinf(hops_to(graph, [], len(goals))).all()
    assert len(goal_graph(goals[:1])[0]) == 0


def _run(walk: bool, steps: int = 900):
    goals = hex_block(3)
    seated = goals[1:]                                # every goal but the centre
    free = np.array([[2.6, 0.3]])                    # one robot outside the block
    world = SimWorld(CFG, np.concatenate([seated, free]), safety=SafetyPipeline(SafetyShield(CFG), walk=walk))
    world.set_goals(goals)
    k = len(goals)
    for _ in range(steps):
        pos, vel = world.pos, world.vel
        covered = (np.linalg.norm(pos[:, None] - goals[None], axis=2) < R).any(axis=0)
        for i in range(k):
            d = np.linalg.norm(goals - pos[i], axis=1)
            if d.min() < R:                           # a seated robot's policy holds it on its goal
                u = 2.0 * (goals[d.argmin()] - pos[i]) - 0.5 * vel[i]
            else:                                     # a free one heads for the nearest empty goal
                h = np.flatnonzero(~covered)[d[~covered].argmin()]
                u = 2.0 * (goals[h] - pos[i]) - 0.5 * vel[i]
            world.set_offset(i, tuple(np.clip(u, -1, 1)))
        world.step()
        if completion_rate(world.pos, goals, R) == 1.0:
            break
    return world, goals


@pytest.mark.parametrize("walk", [True, False])
def test_an_enclosed_empty_goal_is_filled_only_with_the_walk(walk):
    world, goals = _run(walk)
    done = completion_rate(world.pos, goals, R) == 1.0
    assert done == walk, world.safety.stats()
    if walk:
        assert world.safety.stats()["walk_steps_in"] >= 3     # the vacancy walked out 3 rings


def test_no_vacancy_no_change_and_bad_settings_raise():
    goals = hex_block(2)
    pos = goals + 0.02
    u = np.random.default_rng(1).uniform(-1, 1, pos.shape)
    walk = VacancyWalk(CFG, hold=0.0)
    for t in (0.0, 0.1, 5.0):
        assert np.array_equal(walk.apply(pos, np.zeros_like(pos), goals, u, t), u)
    with pytest.raises(ValueError, match="VacancyWalk.hold"):
        VacancyWalk(CFG, hold=-1.0)
    with pytest.raises(ValueError, match="VacancyWalk.gain"):
        VacancyWalk(CFG, gain=0.0)


def test_the_pipeline_walks_only_with_the_shield_and_walk_false_leaves_it_out():
    goals = hex_block(2)
    pos = np.concatenate([goals[1:], [[1.6, 0.2]]])       # the centre goal empty, one robot outside
    vel, u = np.zeros_like(pos), np.zeros_like(pos)
    plain, no_walk, walking = SafetyPipeline(walk=True), SafetyPipeline(SafetyShield(CFG), walk=False), \
        SafetyPipeline(SafetyShield(CFG))
    shield = SafetyShield(CFG)
    for now in np.arange(0.0, 3.0, 0.1):
        assert np.array_equal(plain.team(pos, vel, goals, u, now), u)
        assert np.array_equal(no_walk.team(pos, vel, goals, u, now), shield.filter(pos, vel, u))
        out = walking.team(pos, vel, goals, u, now)
    assert "walk_steps_in" not in plain.stats() and "walk_steps_in" not in no_walk.stats()
    assert walking.stats()["walk_steps_in"] == 1 and np.abs(out).sum() > 0   # after the 2 s hold, one steps in


def _enclosed():
    """The centre goal of a 2-ring hex block empty, every other goal seated, one free robot outside."""
    goals = hex_block(2)
    return goals, np.concatenate([goals[1:], [[1.6, 0.2]]])


def test_no_robot_walks_into_a_goal_another_stage_moves_a_robot_to():
    goals, pos = _enclosed()
    vel, u = np.zeros_like(pos), np.zeros_like(pos)
    for reserved, wanted in ((None, 1), ([0], 0)):
        walk = VacancyWalk(CFG)
        for now in np.arange(0.0, 3.0, 0.1):
            walk.apply(pos, vel, goals, u, now, reserved=reserved)
        assert walk.stats["steps_in"] == wanted, (reserved, walk.stats)


def test_a_clock_that_goes_back_starts_the_holds_again():
    """After the clock goes back (a simulation started again) the empty goal's hold counts from then, not
    from the old run's times: no one steps in before `hold` s of the new clock."""
    goals, pos = _enclosed()
    vel, u = np.zeros_like(pos), np.zeros_like(pos)
    walk = VacancyWalk(CFG)
    walk.apply(pos, vel, goals, u, 100.0)
    for now in np.arange(0.0, 1.9, 0.1):
        walk.apply(pos, vel, goals, u, now)
    assert walk.stats["steps_in"] == 0
    for now in np.arange(1.9, 3.0, 0.1):
        walk.apply(pos, vel, goals, u, now)
    assert walk.stats["steps_in"] == 1
