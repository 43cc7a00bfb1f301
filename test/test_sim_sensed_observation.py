"""The sensed observations (actor specs sensed/1, sensed/2, sensed/3 and sensed/4): held goals, sensed robots, the
nearest goal not known held, the sensed robots' velocities, remembered held goals (WorldObserver), and
numpy and torch agreeing."""
import numpy as np
import pytest
import torch

from lgpf_sim.world.sensed_observation import (approaching, claimed_goals, closest_sensed, held_goals,
                                               observe_sensed, sensed_layout, sensed_obs_dim)

R, HW = 0.15, 3.0


def spans(k, velocities=False):
    """This test's own spelling of the layout (the module docstring's), as slices."""
    out, i = {}, 0
    for name, n in (("vel", 2), ("pos", 2), ("goal_rel", 2 * k), ("goal_held", k), ("robot_rel", 2 * k),
                    ("present", k), ("free_rel", 2), ("free_exists", 1)) + ((("robot_vel", 2 * k),) if velocities else ()):
        out[name] = slice(i, i + n)
        i += n
    return out


def slots(obs, k, velocities=False):
    """Split one robot's observation into its named parts (and check the module's layout is this one)."""
    o, layout = np.asarray(obs), spans(k, velocities)
    assert sensed_layout(k, velocities) == layout
    assert layout[next(reversed(layout))].stop == o.shape[-1] == sensed_obs_dim(k, velocities)
    return {name: o[..., part] for name, part in layout.items()}


def observe(pos, vel, goals, k=2, sensing=1.0):
    return observe_sensed(np.asarray(pos, float), np.asarray(vel, float), np.asarray(goals, float), k,
                          radius=R, half_width=HW, sensing_radius=sensing)


def test_a_goal_held_by_a_sensed_robot_is_flagged_and_the_free_goal_points_past_it():
    # robot 0 at the origin; robot 1 sits on goal A (0.3, 0); goal B (2, 0) is free and far
    pos = [[0.0, 0.0], [0.3, 0.0]]
    goals = [[0.3, 0.0], [2.0, 0.0]]
    p = slots(observe(pos, np.zeros((2, 2)), goals)[0], 2)
    np.testing.assert_allclose(p["goal_rel"], [0.3, 0.0, 2.0, 0.0])
    np.testing.assert_array_equal(p["goal_held"], [1.0, 0.0])
    np.testing.assert_allclose(p["robot_rel"], [0.3, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(p["present"], [1.0, 0.0])
    np.testing.assert_allclose(p["free_rel"], [2.0, 0.0])
    assert p["free_exists"][0] == 1.0
    # robot 1 is on goal A itself: its own goal is not held for it
    q = slots(observe(pos, np.zeros((2, 2)), goals)[1], 2)
    np.testing.assert_array_equal(q["goal_held"], [0.0, 0.0])
    np.testing.assert_allclose(q["free_rel"], [0.0, 0.0])


def test_robots_beyond_the_sensing_radius_are_neither_seen_nor_hold_goals():
    pos = [[0.0, 0.0], [1.5, 0.0]]
    goals = [[1.5, 0.0], [-1.0, 0.0]]
    p = slots(observe(pos, np.zeros((2, 2)), goals, sensing=1.0)[0], 2)
    np.testing.assert_array_equal(p["present"], [0.0, 0.0])
    np.testing.assert_allclose(p["robot_rel"], 0.0)
    np.testing.assert_array_equal(p["goal_held"], [0.0, 0.0])      # nearest first: (-1,0) then (1.5,0)
    np.testing.assert_allclose(p["free_rel"], [-1.0, 0.0])
    seen = slots(observe(pos, np.zeros((2, 2)), goals, sensing=2.0)[0], 2)
    np.testing.assert_array_equal(seen["goal_held"], [0.0, 1.0])
    np.testing.assert_array_equal(seen["present"], [1.0, 0.0])


def test_when_every_goal_is_known_held_no_free_goal_is_given():
    pos = [[0.0, 0.0], [0.3, 0.0], [-0.3, 0.0]]
    goals = [[0.3, 0.0], [-0.3, 0.0]]
    p = slots(observe(pos, np.zeros((3, 2)), goals)[0], 2)
    np.testing.assert_array_equal(p["goal_held"], [1.0, 1.0])
    assert p["free_exists"][0] == 0.0
    np.testing.assert_allclose(p["free_rel"], 0.0)


def test_position_is_scaled_by_the_half_width_and_velocity_kept():
    p = slots(observe([[1.5, -3.0]], [[0.2, -0.1]], [[0.0, 0.0]], k=1), 1)
    np.testing.assert_allclose(p["pos"], [[0.5, -1.0]])
    np.testing.assert_allclose(p["vel"], [[0.2, -0.1]])
    np.testing.assert_array_equal(p["present"], [[0.0]])          # alone: no robot slot filled


def test_held_goals_ignores_the_observer_itself():
    goal_dist = np.array([[0.0], [1.0]])
    robot_dist = np.array([[np.inf, 0.5], [0.5, np.inf]])
    np.testing.assert_array_equal(held_goals(goal_dist, robot_dist, R, 1.0), [[False], [True]])
    # an infinite sensing radius senses every other robot, but still not the observer itself
    np.testing.assert_array_equal(held_goals(goal_dist, robot_dist, R, np.inf), [[False], [True]])
    torch_held = held_goals(torch.tensor(goal_dist), torch.tensor(robot_dist), R, float("inf"))
    np.testing.assert_array_equal(torch_held.numpy(), [[False], [True]])


@pytest.mark.parametrize("k", [1, 5])
def test_numpy_and_torch_agree_batched(k):
    rng = np.random.default_rng(0)
    pos = rng.uniform(-HW, HW, (4, 12, 2))
    vel = rng.normal(0, 0.3, (4, 12, 2))
    goals = pos[:, :10] + rng.normal(0, 0.05, (4, 10, 2))    # many goals held
    kw = dict(radius=R, half_width=HW, sensing_radius=1.5)
    a = observe_sensed(pos, vel, goals, k, **kw)
    b = observe_sensed(torch.from_numpy(pos), torch.from_numpy(vel), torch.from_numpy(goals), k, **kw).numpy()
    assert a.shape == (4, 12, sensed_obs_dim(k))
    np.testing.assert_allclose(a, b, atol=1e-12)
    for e in range(4):   # the batch is the same as one team at a time
        np.testing.assert_allclose(a[e], observe_sensed(pos[e], vel[e], goals[e], k, **kw), atol=1e-12)
    assert slots(a, k)["goal_held"].sum() > 0


def test_sensed_2_adds_the_sensed_robots_velocities_relative_to_the_observer():
    pos = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.9], [2.5, 0.0]]        # robot 3 beyond the 1.0 sensing radius
    vel = [[0.1, 0.0], [0.0, 0.3], [-0.2, 0.0], [1.0, 1.0]]
    goals = [[1.0, 1.2], [-1.0, 1.0], [2.0, 2.0], [0.0, -2.3]]        # no two equally near: no ties to break
    kw = dict(radius=R, half_width=HW, sensing_radius=1.0)
    one = observe_sensed(np.array(pos), np.array(vel), np.array(goals), 3, **kw)
    two = observe_sensed(np.array(pos), np.array(vel), np.array(goals), 3, velocities=True, **kw)
    assert two.shape == (4, sensed_obs_dim(3, velocities=True)) == (4, 7 + 8 * 3)
    np.testing.assert_array_equal(two[:, :one.shape[1]], one)          # sensed/1 is its prefix
    p = slots(two[0], 3, velocities=True)
    np.testing.assert_allclose(p["robot_rel"], [0.5, 0.0, 0.0, 0.9, 0.0, 0.0])
    np.testing.assert_allclose(p["robot_vel"], [-0.1, 0.3, -0.3, 0.0, 0.0, 0.0])  # nearest first, empty slot 0
    t = observe_sensed(torch.tensor(pos, dtype=torch.float64), torch.tensor(vel, dtype=torch.float64),
                       torch.tensor(goals, dtype=torch.float64), 3, velocities=True, **kw).numpy()
    np.testing.assert_allclose(t, two, atol=1e-12)


def test_approaching_flags_a_robot_whose_sensed_neighbour_comes_within_2R_on_the_present_velocities():
    """Robot 0 at the origin; robot 1 1.0 away. Head-on at 1 m/s each the gap (0.7 to contact) closes in 0.35 s;
    passing 0.4 to the side (> 2 R) it never does; moving apart, or beyond the horizon, neither."""
    kw = dict(radius=R, half_width=HW, sensing_radius=2.0, velocities=True)
    goals = np.array([[2.0, 2.0]])

    def flag(pos1, vel1, horizon=1.0):
        obs = observe_sensed(np.array([[0.0, 0.0], pos1]), np.array([[0.0, 0.0], vel1]), goals, 2, **kw)
        both = approaching(obs, 2, R, horizon)
        np.testing.assert_array_equal(approaching(torch.from_numpy(obs), 2, R, horizon).numpy(), both)
        assert both[0] == both[1]   # the relation is symmetric
        return bool(both[0])
    assert flag([1.0, 0.0], [-2.0, 0.0])
    assert not flag([1.0, 0.0], [-2.0, 0.0], horizon=0.3)
    assert not flag([1.0, 0.4], [-2.0, 0.0])
    assert flag([1.0, 0.25], [-2.0, 0.0])
    assert not flag([1.0, 0.0], [2.0, 0.0])
    assert flag([0.25, 0.0], [1.0, 0.0])            # already in contact, moving apart: still closer than 2 R
    with pytest.raises(ValueError, match="velocities"):
        approaching(observe_sensed(np.zeros((1, 2)), np.zeros((1, 2)), goals, 2, radius=R, half_width=HW,
                                   sensing_radius=1.0), 2, R, 1.0)


def test_closest_sensed_is_the_nearest_sensed_robot_and_inf_for_one_that_senses_none():
    """Robots 0, 1, 2 on a line 0.5 and 0.9 apart, robot 3 far off (sensing radius 1.0): the same distances from
    sensed/1 and sensed/2 (the layout they share at the front), numpy and torch alike."""
    pos = np.array([[0.0, 0.0], [0.5, 0.0], [1.4, 0.0], [0.0, 2.8]])
    goals = np.array([[1.0, 1.2], [-1.0, 1.0], [2.0, 2.0], [0.0, -2.3]])
    kw = dict(radius=R, half_width=HW, sensing_radius=1.0)
    for velocities in (False, True):
        obs = observe_sensed(pos, np.zeros_like(pos), goals, 3, velocities=velocities, **kw)
        near = closest_sensed(obs, 3)
        np.testing.assert_allclose(near, [0.5, 0.5, 0.9, np.inf])
        np.testing.assert_allclose(closest_sensed(torch.from_numpy(obs), 3).numpy(), near)


def test_a_goal_a_nearer_sensed_robot_off_its_goal_claims_is_skipped_by_the_free_goal_slot():
    """Goals A (0, 0) and B (2, 0); robot 0 at (-0.6, 0) and robot 1 at (0.5, 0), both nearest to A, robot 1
    nearer. sensed/2 sends both to A; with claims robot 0 heads for B and robot 1 keeps A. A robot beyond the
    sensing radius claims nothing; with A the only goal, claimed, the slot falls back to A; a robot seated on a
    goal is never claimed off it."""
    kw = dict(radius=R, half_width=HW, sensing_radius=2.0, velocities=True)
    pos, still = np.array([[-0.6, 0.0], [0.5, 0.0]]), np.zeros((2, 2))
    goals = np.array([[0.0, 0.0], [2.0, 0.0]])
    plain = slots(observe_sensed(pos, still, goals, 2, **kw), 2, velocities=True)
    claimed = observe_sensed(pos, still, goals, 2, claims=True, **kw)
    c = slots(claimed, 2, velocities=True)
    np.testing.assert_allclose(plain["free_rel"], [[0.6, 0.0], [-0.5, 0.0]])
    np.testing.assert_allclose(c["free_rel"], [[2.6, 0.0], [-0.5, 0.0]])
    np.testing.assert_array_equal(c["free_exists"], [[1.0], [1.0]])
    for part in ("vel", "pos", "goal_rel", "goal_held", "robot_rel", "present", "robot_vel"):
        np.testing.assert_array_equal(c[part], plain[part])      # only the free-goal slot differs
    t = observe_sensed(torch.from_numpy(pos), torch.from_numpy(still), torch.from_numpy(goals), 2, claims=True, **kw)
    np.testing.assert_allclose(t.numpy(), claimed, atol=1e-12)
    batch = observe_sensed(np.stack([pos, pos[::-1]]), np.zeros((2, 2, 2)), np.stack([goals, goals]), 2, claims=True,
                           **kw)
    np.testing.assert_allclose(batch[0], claimed)
    np.testing.assert_allclose(batch[1], claimed[::-1])
    far = slots(observe_sensed(pos, still, goals, 2, claims=True, **{**kw, "sensing_radius": 1.0}), 2, velocities=True)
    np.testing.assert_allclose(far["free_rel"], plain["free_rel"])          # 1.1 apart: neither senses the other
    only_a = slots(observe_sensed(pos, still, goals[:1], 2, claims=True, **kw), 2, velocities=True)
    np.testing.assert_allclose(only_a["free_rel"], [[0.6, 0.0], [-0.5, 0.0]])
    # robot 1 seated on A (0.05 off it), robot 0 right beside: A is held for robot 0, robot 1's own goal stays A
    seated = np.array([[-0.2, 0.0], [0.05, 0.0]])
    gd = np.linalg.norm(seated[:, None] - goals[None], axis=-1)
    rd = np.linalg.norm(seated[:, None] - seated[None], axis=-1) + np.diag([np.inf, np.inf])
    held = held_goals(gd, rd, R, 2.0)
    assert not claimed_goals(held, gd, rd, R, 2.0)[1].any()
    s = slots(observe_sensed(seated, still, goals, 2, claims=True, **kw), 2, velocities=True)
    np.testing.assert_allclose(s["free_rel"], [[2.2, 0.0], [-0.05, 0.0]])


def test_bad_shapes_and_values_are_refused():
    with pytest.raises(ValueError, match="pos and vel"):
        observe_sensed(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((2, 2)), 2, radius=R, half_width=HW,
                       sensing_radius=1.0)
    with pytest.raises(ValueError, match="sensing_radius"):
        observe(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)), sensing=0.0)


# ---- sensed/3: remembered held goals (lgpf_sim.world.observation.WorldObserver) ---------------------------

def memory_world(sensing=1.0):
    from lgpf_sim.world.config import WorldConfig
    return WorldConfig(observation="sensed_memory", sensing_radius=sensing, k_nearest=2, radius=R, half_width=HW)


def test_a_goal_seen_held_stays_known_held_out_of_sight_until_it_is_seen_free():
    from lgpf_sim.world.observation import WorldObserver, observe_world
    cfg = memory_world()
    observer = WorldObserver(cfg)
    goals = np.array([[0.5, 0.0], [-2.0, 0.0], [2.2, 0.0]])
    still = np.zeros((2, 2))
    # robot 1 sits on goal 0, which robot 0 (at the origin) sees held; the free goal is (-2, 0)
    first = slots(observer.observe(np.array([[0.0, 0.0], [0.5, 0.0]]), still, goals)[0], 2, velocities=True)
    np.testing.assert_allclose(first["free_rel"], [-2.0, 0.0])
    # robot 0 steps back
    away = np.array([[-0.6, 0.0], [0.5, 0.0]])      # robot 1 at 1.1 > 1.0: not sensed any more
    remembered = slots(observer.observe(away, still, goals)[0], 2, velocities=True)
    forgetful = slots(observe_world(away, still, goals, cfg)[0], 2, velocities=True)
    np.testing.assert_allclose(forgetful["free_rel"], [1.1, 0.0])   # sensed/2 alone: goal 0 looks free
    np.testing.assert_allclose(remembered["free_rel"], [-1.4, 0.0])  # sensed/3: goal 0 is remembered held
    np.testing.assert_array_equal(remembered["goal_held"], [1.0, 0.0])   # nearest: goal 0 (1.1), then (-2, 0)
    # robot 1 leaves goal 0; robot 0 comes back until goal 0 and all within R of it are in view: seen free
    back = np.array([[0.0, 0.0], [2.0, 2.0]])
    again = slots(observer.observe(back, still, goals)[0], 2, velocities=True)
    np.testing.assert_array_equal(again["goal_held"], [0.0, 0.0])
    np.testing.assert_allclose(again["free_rel"], [0.5, 0.0])


def test_sensed_claims_remembers_as_sensed_memory_does_and_only_its_free_goal_slot_differs():
    from lgpf_sim.world.observation import WorldObserver, world_obs_dim
    memory, claims = memory_world(), memory_world().replace(observation="sensed_claims")
    assert world_obs_dim(claims) == world_obs_dim(memory)
    goals = np.array([[0.5, 0.0], [-2.0, 0.0], [2.2, 0.0]])
    a, b = WorldObserver(memory), WorldObserver(claims)
    assert b.remembers
    still = np.zeros((2, 2))
    for pos in ([[0.0, 0.0], [0.5, 0.0]], [[-0.6, 0.0], [0.5, 0.0]]):
        pa, pb = (slots(o.observe(np.array(pos), still, goals)[0], 2, velocities=True) for o in (a, b))
        np.testing.assert_array_equal(pb["goal_held"], pa["goal_held"])   # goal 0 remembered held by both
        np.testing.assert_allclose(pb["free_rel"], pa["free_rel"])          # robot 1 is seated: claims nothing


def test_the_memory_is_forgotten_with_new_goals_other_robots_or_a_reset():
    from lgpf_sim.world.observation import WorldObserver
    observer = WorldObserver(memory_world())
    goals = np.array([[0.5, 0.0], [-2.0, 0.0]])
    pos, away, still = np.array([[0.0, 0.0], [0.5, 0.0]]), np.array([[-0.6, 0.0], [0.5, 0.0]]), np.zeros((2, 2))

    def free_after_seeing_goal_0_held(**step):
        observer.observe(pos, still, goals, robot_ids=[0, 1])
        return slots(observer.observe(away, still, step.get("goals", goals), robot_ids=step.get("ids", [0, 1]))[0],
                     2, velocities=True)["free_rel"]

    np.testing.assert_allclose(free_after_seeing_goal_0_held(), [-1.4, 0.0])
    moved = goals + [[0.0, 0.01], [0.0, 0.0]]           # a new goal list: nothing of the old one is known
    np.testing.assert_allclose(free_after_seeing_goal_0_held(goals=moved), [1.1, 0.01])
    np.testing.assert_allclose(free_after_seeing_goal_0_held(ids=[0, 2]), [1.1, 0.0])
    observer.observe(pos, still, goals)
    observer.reset()
    np.testing.assert_allclose(slots(observer.observe(away, still, goals)[0], 2, velocities=True)["free_rel"],
                               [1.1, 0.0])


def test_numpy_and_torch_observers_agree_and_a_batch_resets_one_world():
    from lgpf_sim.world.observation import WorldObserver, observe_world
    rng = np.random.default_rng(5)
    cfg = memory_world(sensing=1.5)
    goals = rng.uniform(-2, 2, (3, 8, 2))
    pos = goals + rng.normal(0, 0.05, goals.shape)     # on their goals at first: the goals are seen held
    batch, singles = WorldObserver(cfg), [WorldObserver(cfg) for _ in range(3)]
    remembered = 0
    for step in range(6):
        pos = pos + rng.normal(0, 0.3, pos.shape) * (step > 0)
        vel = rng.normal(0, 0.2, pos.shape)
        if step == 3:   # world 1 starts over (same goals): only its memory goes
            batch.reset(torch.tensor([1]))
            singles[1].reset()
        got = batch.observe(torch.from_numpy(pos), torch.from_numpy(vel), torch.from_numpy(goals)).numpy()
        for e in range(3):
            np.testing.assert_allclose(got[e], singles[e].observe(pos[e], vel[e], goals[e]), atol=1e-12)
        remembered += int(np.abs(got - observe_world(pos, vel, goals, cfg)).max() > 0)
    assert remembered >= 2   # memory changed the observations, so the comparison saw it at work


@pytest.mark.parametrize("grid", [False, True])
def test_the_nearest_sensed_robots_from_the_sorted_pairs_are_nearest_ks(grid):
    from lgpf_sim.world.array_backend import nearest_k
    from lgpf_sim.world.sensed_observation import SensedNeighbourhood
    rng = np.random.default_rng(7)
    pos = rng.uniform(-6, 6, (400, 2))
    if grid:                      # a 0.25 grid: many robots at equal distances (the fixed-point ties)
        pos = np.round(pos * 4) / 4
    hood = SensedNeighbourhood(pos, rng.uniform(-6, 6, (50, 2)), 0.15, 1.5)
    index, present = hood._nearest_sensed(5)
    expected, dist = nearest_k(pos, pos, 5, exclude_self=True, upper=1.5)
    assert np.array_equal(index, expected) and np.array_equal(present, dist < np.inf)
    assert (~present).any() and present.any()     # some robots sense fewer than 5
