"""The assigned-goal ORCA teacher (lgpf_policy.assigned_orca): each robot's goal of the optimal assignment among
the robots it senses, and the teacher forming episodes as free-goal ORCA does."""
import numpy as np
import pytest
from lgpf_sim.world import metrics
from lgpf_sim.world.baselines import optimal_assignment
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import run_episode
from lgpf_sim.world.episodes import episode_sets

from lgpf_policy.assigned_orca import AssignedGoalOrcaController
from lgpf_sim.world.assignment import neighbourhood_assignment

CFG = WorldConfig(observation="sensed_claims", sensing_radius=4.0)
R = CFG.radius


def nothing_held(k, g):
    return np.zeros((k, g), dtype=bool)


def test_with_everyone_sensed_each_robot_takes_its_goal_of_the_optimal_assignment():
    rng = np.random.default_rng(3)
    pos, goals = rng.uniform(-2.5, 2.5, (8, 2)), rng.uniform(-2.5, 2.5, (8, 2))
    chosen = neighbourhood_assignment(pos, goals, nothing_held(8, 8), R, sensing_radius=100.0)
    np.testing.assert_array_equal(chosen, optimal_assignment(pos, goals))


def test_the_nearest_free_goal_would_leave_the_far_goal_to_the_far_robot_and_the_assignment_does_not():
    # robot 0 is nearest to goal 0 and robot 1 nearer still to it; goal 1 lies beyond robot 0. Nearest-first
    # sends robot 1 to goal 0 and robot 0 on to goal 1; the assignment does the same, and does not send robot 0
    # (who is nearest to goal 0 of the goals left to it) back across
    pos = np.array([[0.0, 0.0], [-1.0, 0.0]])
    goals = np.array([[-0.6, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(neighbourhood_assignment(pos, goals, nothing_held(2, 2), R, 4.0), [1, 0])
    # a robot seated on a goal gives it up when that shortens the pair's squared distances: robot 0 sits on
    # goal 0 between robot 1 and the free goal 1, so robot 0 moves on and robot 1 takes goal 0
    pos = np.array([[0.0, 0.0], [-1.0, 0.0]])
    goals = np.array([[0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(neighbourhood_assignment(pos, goals, nothing_held(2, 2), R, 4.0), [1, 0])


def test_a_goal_remembered_held_by_a_robot_not_sensed_now_is_left_out_and_one_held_by_a_sensed_robot_is_not():
    # robot 1 sits on goal 0, goal 1 just beyond it; robot 0 remembers goal 0 held
    pos = np.array([[-0.5, 0.0], [0.1, 0.0]])
    goals = np.array([[0.0, 0.0], [0.6, 0.0]])
    held = np.array([[True, False], [False, False]])
    # robot 1 (0.6 m off) not sensed: goal 0 is out of robot 0's assignment, which leaves it goal 1
    assert neighbourhood_assignment(pos, goals, held, R, sensing_radius=0.55)[0] == 1
    # sensed, robot 1 and goal 0 are in it: robot 1 moving on to goal 1 and robot 0 taking goal 0 is cheaper
    np.testing.assert_array_equal(neighbourhood_assignment(pos, goals, held, R, sensing_radius=4.0), [0, 1])


def test_keep_holds_a_robot_to_its_previous_goal_between_two_of_nearly_equal_cost():
    pos = np.array([[0.0, 0.0]])
    goals = np.array([[1.0, 0.0], [-1.02, 0.0]])
    assert neighbourhood_assignment(pos, goals, nothing_held(1, 2), R, 4.0)[0] == 0
    assert neighbourhood_assignment(pos, goals, nothing_held(1, 2), R, 4.0, previous=np.array([1]), keep=0.2)[0] == 1
    assert neighbourhood_assignment(pos, goals, nothing_held(1, 2), R, 4.0, previous=np.array([1]), keep=0.0)[0] == 0
    with pytest.raises(ValueError, match="keep"):
        neighbourhood_assignment(pos, goals, nothing_held(1, 2), R, 4.0, keep=1.0)
    with pytest.raises(ValueError, match="keep"):
        AssignedGoalOrcaController(CFG, keep=-0.1)


def test_more_robots_near_than_goals_left_sends_the_left_over_robot_to_its_nearest_goal():
    pos = np.array([[0.0, 0.0], [0.4, 0.0], [-0.4, 0.0]])
    goals = np.array([[0.5, 0.0], [-0.5, 0.0]])
    chosen = neighbourhood_assignment(pos, goals, nothing_held(3, 2), R, 4.0)
    assert chosen[1] == 0 and chosen[2] == 1 and chosen[0] in (0, 1)


def test_the_teacher_forms_random_episodes_without_collisions_and_forgets_on_reset():
    teacher = AssignedGoalOrcaController(CFG)
    for _, starts, goals in episode_sets(10, 2, CFG, 7):
        traj = run_episode(teacher, starts, goals, CFG)
        assert metrics.completion_rate(traj[-1], goals, R) == 1.0
        assert metrics.collisions(traj, R) == 0
    teacher.reset(starts, goals)
    assert teacher.memory is None and teacher.previous is None


def test_lgpf_eval_and_the_imitation_know_the_teacher_by_name():
    from lgpf_policy.evaluate import make_controller
    from lgpf_policy.imitation import make_teacher
    assert isinstance(make_controller("assigned_orca", 10, CFG, {}, shield=False), AssignedGoalOrcaController)
    teacher = make_teacher("assigned_orca", CFG, margin=0.3, stall_margin=0.0, stall_turn=-45.0)
    assert isinstance(teacher, AssignedGoalOrcaController) and teacher.radius == pytest.approx(1.3 * R)


def test_the_assigned_slot_policy_reads_sensed_4_with_the_assignment_goal_in_the_free_goal_slot():
    from lgpf_sim.world.observation import WorldObserver
    from lgpf_sim.world.observation_kinds import KINDS

    from lgpf_policy.assigned_orca import AssignedSlotPolicy
    policy = AssignedSlotPolicy("imitation_claims", CFG)
    _, starts, goals = episode_sets(10, 1, CFG, 5)[0]
    policy.reset(starts, goals)
    vel = np.zeros_like(starts)
    obs = policy.observe(starts, vel, goals)
    plain = WorldObserver(CFG).observe(starts, vel, goals)
    slots = KINDS["sensed_claims"].slots(CFG.k_nearest)
    free = np.r_[slots["free_rel"], slots["free_exists"]]
    others = np.setdiff1d(np.arange(obs.shape[1]), free)
    np.testing.assert_allclose(obs[:, others], plain[:, others])
    chosen = neighbourhood_assignment(starts, goals, np.zeros((10, 10), dtype=bool), R, CFG.sensing_radius)
    np.testing.assert_allclose(obs[:, slots["free_rel"]], goals[chosen] - starts)
    assert (obs[:, slots["free_exists"]] == 1).all()
    traj = run_episode(policy, starts, goals, CFG)
    assert metrics.completion_rate(traj[-1], goals, R) == 1.0
    with pytest.raises(ValueError, match="sensed/4"):
        AssignedSlotPolicy("pic_k10", CFG)


def test_a_dagger_episode_with_assigned_slot_fits_on_the_observations_the_assigned_slot_policy_reads():
    from lgpf_sim.world.observation_kinds import KINDS

    from lgpf_policy.assigned_orca import AssignedSlotPolicy
    from lgpf_policy.imitation import ImitationSettings, make_teacher, rollout
    from lgpf_policy.networks import Actor
    with pytest.raises(ValueError, match="assigned_slot"):
        ImitationSettings("free_goal_orca", assigned_slot=True)
    _, starts, goals = episode_sets(10, 1, CFG, 9)[0]
    actor = Actor(KINDS["sensed_claims"].dim(CFG.k_nearest), 32, output="sigmoid")
    x, y, _ = rollout(actor, make_teacher("assigned_orca", CFG, 0.3), CFG, starts, goals, 5, 1.0,
                      np.random.default_rng(0), assigned_slot=True)
    # beta 1: the teacher drives, so the first step's observations are those of the start
    slot = AssignedSlotPolicy(None, CFG)
    slot.reset(starts, goals)
    np.testing.assert_allclose(x[:10], slot.observe(starts, np.zeros_like(starts), goals), atol=1e-6)
    plain, _, _ = rollout(actor, make_teacher("assigned_orca", CFG, 0.3), CFG, starts, goals, 5, 1.0,
                          np.random.default_rng(0))
    free = KINDS["sensed_claims"].slots(CFG.k_nearest)["free_rel"]
    assert not np.allclose(x[:10, free], plain[:10, free])     # the nearest free goal is not the assignment's
