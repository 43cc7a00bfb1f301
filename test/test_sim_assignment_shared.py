"""neighbourhood_assignment (what the robots share built once) against neighbourhood_assignment_per_robot (each
robot building its own group, open goals and candidates, and solving them): the same goal for every robot, on
random scenes and on scenes built to tie, with keep discounts, remembered-held goals, groups of one, groups that
overlap, more robots than goals, distances exactly at the radii, and both ways of looking up the distances."""
import numpy as np
import pytest

from lgpf_sim.world import assignment
from lgpf_sim.world.assignment import neighbourhood_assignment, neighbourhood_assignment_per_robot

R = 0.15


def same(pos, goals, held, radius, sensing_radius, previous=None, keep=0.0):
    got = neighbourhood_assignment(pos, goals, held, radius, sensing_radius, previous, keep)
    want = neighbourhood_assignment_per_robot(pos, goals, held, radius, sensing_radius, previous, keep)
    np.testing.assert_array_equal(got, want)
    return got


def scene(rng, k, g, half_width):
    return rng.uniform(-half_width, half_width, (k, 2)), rng.uniform(-half_width, half_width, (g, 2))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("sensing_radius", [0.3, 1.0, 2.5, 100.0])
def test_random_scenes_with_memories_and_previous_choices(seed, sensing_radius):
    rng = np.random.default_rng(seed)
    k, g = int(rng.integers(1, 60)), int(rng.integers(1, 70))
    pos, goals = scene(rng, k, g, 3.0)
    goals[: g // 3] = pos[rng.integers(0, k, g // 3)] + rng.normal(0, 0.05, (g // 3, 2))   # robots on goals
    held = rng.random((k, g)) < rng.choice([0.0, 0.2, 0.6, 0.95])
    previous = rng.integers(-1, g, k)
    for keep in (0.0, 0.2, 0.5):
        same(pos, goals, held, R, sensing_radius, previous, keep)
    same(pos, goals, held, R, sensing_radius)


@pytest.mark.parametrize("seed", range(4))
def test_robots_left_out_of_the_plan_are_no_ones_group_member_in_every_path(seed):
    from lgpf_sim.world.assignment import neighbourhood_assignment_dense
    rng = np.random.default_rng(100 + seed)
    k, g = int(rng.integers(5, 40)), int(rng.integers(3, 40))
    pos, goals = scene(rng, k, g, 3.0)
    members = rng.random(k) < 0.7
    members[0] = False
    outside = np.flatnonzero(~members)       # goals under robots left out, and under members too
    goals[:2] = pos[outside[0]] + rng.normal(0, 0.05, 2), pos[int(rng.integers(0, k))] + rng.normal(0, 0.05, 2)
    held = rng.random((k, g)) < 0.3
    held[:, 0] = True                        # every robot knows the left-out robot's goal held
    previous = rng.integers(-1, g, k)
    got = neighbourhood_assignment(pos, goals, held, R, 1.5, previous, 0.5, members)
    np.testing.assert_array_equal(got, neighbourhood_assignment_per_robot(pos, goals, held, R, 1.5, previous, 0.5,
                                                                          members))
    np.testing.assert_array_equal(got, neighbourhood_assignment_dense(pos, goals, held, R, 1.5, previous, 0.5,
                                                                      members))
    # a robot left out changes nobody's problem but its own: the same choices as with it far away
    moved = pos.copy()
    moved[~members] = 1000.0 + np.arange(int((~members).sum()))[:, None] * 10.0
    far = neighbourhood_assignment(moved, goals, held, R, 1.5, previous, 0.5)
    np.testing.assert_array_equal(got[members], far[members])
    every = neighbourhood_assignment(pos, goals, held, R, 1.5, previous, 0.5, np.ones(k, bool))
    np.testing.assert_array_equal(every, neighbourhood_assignment(pos, goals, held, R, 1.5, previous, 0.5))


def test_members_must_be_one_flag_per_robot():
    pos, goals = np.zeros((3, 2)), np.ones((2, 2))
    with pytest.raises(ValueError, match="one bool per robot"):
        neighbourhood_assignment(pos, goals, np.zeros((3, 2), bool), R, 1.0, members=[True, False])


def test_a_lattice_ties_everywhere_and_both_paths_break_the_ties_alike():
    # robots and goals on one integer lattice: equal squared distances, equal sums, robots exactly on goals (in
    # these scenes 40 of 240 robots' goals change when the solver is handed its columns reversed)
    xs = np.arange(-4.0, 5.0)
    lattice = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
    rng = np.random.default_rng(3)
    for trial in range(8):
        pos = lattice[rng.choice(len(lattice), 30, replace=False)] + rng.choice([0.0, 0.5], (30, 2))
        goals = lattice[rng.choice(len(lattice), 40, replace=False)]
        held = rng.random((30, 40)) < 0.3
        previous = rng.integers(-1, 40, 30)
        chosen = same(pos, goals, held, 1.0, 2.0, previous, 0.5)          # R and sensing radius on the lattice
        same(pos, goals, held, 1.0, 2.0)
        same(pos, goals, np.zeros_like(held), 0.5, 1.0 + 0.5 * (trial % 3))
        assert ((chosen >= -1) & (chosen < len(goals))).all() and (chosen >= 0).any()


def test_distances_exactly_at_the_radius_and_the_sensing_radius():
    # 0.25 and 1.0 are exact in binary: robots at exactly R from goals, exactly the sensing radius apart
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 1.0], [0.25, 1.0]])
    goals = np.array([[0.25, 0.0], [1.0, 0.25], [2.0, 0.0], [0.0, 1.25], [0.5, 0.5], [3.0, 0.0]])
    for held_fraction in (0.0, 0.5, 1.0):
        held = np.random.default_rng(1).random((5, 6)) < held_fraction
        same(pos, goals, held, 0.25, 1.0, np.array([0, 1, -1, 5, 4]), 0.5)


def test_groups_of_one_take_their_nearest_open_goal():
    pos = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    goals = np.array([[0.5, 0.0], [0.0, 0.4], [5.2, 0.0], [9.0, 0.0], [11.0, 0.0]])
    held = np.zeros((3, 5), dtype=bool)
    held[0, 1] = True                                      # robot 0 remembers goal 1 held
    chosen = same(pos, goals, held, R, 1.0)
    np.testing.assert_array_equal(chosen, [0, 2, 3])      # 9.0 and 11.0 tie for robot 2: the lower index
    np.testing.assert_array_equal(same(pos, goals, held, R, 1.0, np.array([-1, -1, 4]), 0.5), [0, 2, 4])


def test_more_robots_than_open_goals_and_none_open():
    rng = np.random.default_rng(5)
    pos, goals = scene(rng, 25, 6, 1.0)
    for held in (np.zeros((25, 6), dtype=bool), rng.random((25, 6)) < 0.7, np.ones((25, 6), dtype=bool)):
        chosen = same(pos, goals, held, R, 0.8, rng.integers(-1, 6, 25), 0.5)
        if not held.any():
            assert len(set(chosen[chosen >= 0].tolist())) == 6   # nothing remembered: every goal someone's
    far = goals + np.array([50.0, 0.0])                     # no robot within R of a goal, every goal held
    chosen = same(pos, far, np.ones((25, 6), dtype=bool), R, 0.8, rng.integers(-1, 6, 25), 0.5)
    np.testing.assert_array_equal(chosen, -1)              # all held, nobody on a goal: nothing open


def test_many_remembered_goals_widen_the_search_as_the_per_robot_path_does(monkeypatch):
    # a dense swarm that remembers most goals held: members run past their first n goals and past the whole
    # nearest list, so all three searches of _mark_candidates are taken
    rng = np.random.default_rng(7)
    pos, goals = scene(rng, 200, 220, 4.0)
    held = rng.random((200, 220)) < 0.9
    previous = rng.integers(-1, 220, 200)
    widened = []
    original = assignment._candidates
    monkeypatch.setattr(assignment, "_candidates", lambda *a: widened.append(1) or original(*a))
    chosen = neighbourhood_assignment(pos, goals, held, R, 1.2, previous, 0.5)
    assert widened, "no group needed the wider search"
    monkeypatch.setattr(assignment, "_candidates", original)
    np.testing.assert_array_equal(chosen, neighbourhood_assignment_per_robot(pos, goals, held, R, 1.2, previous, 0.5))
    same(pos, goals, rng.random((200, 220)) < 0.5, R, 1.2, previous, 0.5)


def test_overlapping_groups_at_a_density_like_the_deployed_worlds_and_the_block_by_block_distances(monkeypatch):
    rng = np.random.default_rng(11)
    pos, goals = scene(rng, 300, 300, 9.0)                 # about one robot a unit squared, as at K = 30
    held = rng.random((300, 300)) < 0.1
    previous = rng.integers(-1, 300, 300)
    table = same(pos, goals, held, R, 4.0, previous, 0.5)
    monkeypatch.setattr(assignment, "DENSE_DISTANCES", 0)  # each group's distances computed block by block
    np.testing.assert_array_equal(same(pos, goals, held, R, 4.0, previous, 0.5), table)


def test_bad_keep_is_refused_by_both():
    pos = np.zeros((1, 2))
    for solve in (neighbourhood_assignment, neighbourhood_assignment_per_robot):
        with pytest.raises(ValueError, match="keep must be in"):
            solve(pos, pos, np.zeros((1, 1), dtype=bool), R, 1.0, keep=1.0)


def test_the_sensed5_observer_gives_numpy_and_torch_worlds_the_same_slots_and_choices_step_after_step():
    torch = pytest.importorskip("torch")
    from lgpf_sim.world.config import deployed_world
    from lgpf_sim.world.observation import WorldObserver
    cfg = deployed_world().replace(observation="sensed_assigned", sensing_radius=4.0).for_robots(60, 30)
    rng = np.random.default_rng(2)
    pos = rng.uniform(-cfg.half_width, cfg.half_width, (2, 60, 2))
    goals = rng.uniform(-cfg.half_width, cfg.half_width, (2, 60, 2))
    on_numpy, on_torch = WorldObserver(cfg), WorldObserver(cfg)
    for _ in range(4):
        vel = rng.normal(0, 0.1, pos.shape)
        want = on_numpy.observe(pos, vel, goals)
        got = on_torch.observe(*(torch.as_tensor(a) for a in (pos, vel, goals)))
        assert isinstance(got, torch.Tensor)
        np.testing.assert_array_equal(got.numpy(), want)
        np.testing.assert_array_equal(np.asarray(on_torch._previous), on_numpy._previous)
        pos = pos + rng.normal(0, 0.2, pos.shape)
    assert (on_numpy._previous >= 0).all()


def test_held_given_as_integers_is_read_as_bool_in_every_path():
    from lgpf_sim.world.assignment import neighbourhood_assignment_dense
    rng = np.random.default_rng(11)
    pos, goals = scene(rng, 12, 14, 1.5)
    held = (rng.random((12, 14)) < 0.4).astype(np.int64)       # ~1 is -2 (truthy): read as bool it is False
    chosen = same(pos, goals, held, R, 0.8)
    np.testing.assert_array_equal(chosen, same(pos, goals, held.astype(bool), R, 0.8))
    np.testing.assert_array_equal(chosen, neighbourhood_assignment_dense(pos, goals, held, R, 0.8))
