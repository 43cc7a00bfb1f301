"""ORCA, CAPT and greedy behind the Controller interface, scored with the shared metrics."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lgpf_sim.world import metrics
from lgpf_sim.world.baselines import (CaptController, GreedyController, OrcaController, optimal_assignment,
                                synchronized_profile)
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import Controller, run_episode
from lgpf_sim.world.metrics import nearest_other_distances
from lgpf_sim.world.sampling import poisson_disc

CFG = WorldConfig()
R = CFG.radius
CAPT_SPACING = 2 * math.sqrt(2) * R * 1.0001


@settings(max_examples=15, deadline=None)
@given(st.integers(2, 30), st.integers(0, 10_000))
def test_capt_never_collides_when_starts_and_goals_are_2_sqrt2_r_apart(n, seed):
    rng = np.random.default_rng(seed)
    starts = poisson_disc(n, CAPT_SPACING, 1.5, rng)   # a small arena so paths cross a lot
    goals = poisson_disc(n, CAPT_SPACING, 1.5, rng)
    traj = run_episode(CaptController(CFG), starts, goals, CFG, steps=60)
    assert metrics.collisions(traj, R) == 0
    assert nearest_other_distances(traj).min() >= 2 * R - 1e-9
    assert metrics.completion_rate(traj[-1], goals, R) == 1.0


def test_capt_moves_on_straight_lines_and_everyone_arrives_at_the_same_step():
    rng = np.random.default_rng(1)
    starts = poisson_disc(12, CAPT_SPACING, 3.0, rng)
    goals = poisson_disc(12, CAPT_SPACING, 3.0, rng)
    traj = run_episode(CaptController(CFG), starts, goals, CFG)
    targets = goals[optimal_assignment(starts, goals)]
    d = targets - starts
    progress = np.einsum("tkj,kj->tk", traj - starts, d) / (d ** 2).sum(1)
    off_line = traj - (starts + progress[..., None] * d)
    assert np.abs(off_line).max() < 1e-9
    # one common progress for all robots, ending at the goals
    assert np.ptp(progress, axis=1).max() < 1e-9
    np.testing.assert_allclose(traj[-1], targets, atol=1e-6)


def test_synchronized_profile_is_monotone_and_respects_the_offset_bound():
    profile = synchronized_profile(2.0, CFG)
    assert profile[0] == 0.0 and profile[-1] == 1.0
    assert (np.diff(profile) >= -1e-12).all()
    # the implied w_t = (v_{t+1} - 0.75 v_t) / 0.5 with v = dbeta / dt stays within 1 / 2
    speed = np.diff(profile) / CFG.dt
    w = (speed[1:] - 0.75 * speed[:-1]) / CFG.velocity_gain
    assert np.abs(w).max() <= 0.5 + 1e-9


def test_optimal_assignment_minimises_squared_distance():
    starts = np.array([[0.0, 0.0], [1.0, 0.0]])
    goals = np.array([[1.1, 0.0], [0.1, 0.0]])
    assert optimal_assignment(starts, goals).tolist() == [1, 0]


def test_orca_and_greedy_reach_goals_on_an_easy_case():
    starts = np.array([[-2.0, -2.0], [2.0, -2.0], [-2.0, 2.0], [2.0, 2.0]])
    goals = starts * 0.5
    for controller in (OrcaController(CFG), GreedyController(CFG)):
        traj = run_episode(controller, starts, goals, CFG)
        assert metrics.completion_rate(traj[-1], goals, R) == 1.0, controller.name
        assert metrics.collisions(traj, R) == 0, controller.name


def test_orca_avoids_a_head_on_swap_that_greedy_drives_through():
    starts = np.array([[-1.0, 0.0], [1.0, 0.0]])
    goals = np.array([[1.0, 0.0], [-1.0, 0.0]])
    orca = run_episode(OrcaController(CFG), starts, goals, CFG)
    assert metrics.collisions(orca, R) == 0
    assert metrics.completion_rate(orca[-1], goals, R) == 1.0

    class StraightToAssignedGoal(GreedyController):   # greedy's driving, but toward the swap goals
        def reset(self, s, g):
            self.targets = g.copy()
    greedy = run_episode(StraightToAssignedGoal(CFG), starts, goals, CFG)
    assert metrics.collisions(greedy, R) > 0


def test_greedy_robots_pile_onto_a_shared_nearest_goal():
    starts = np.array([[0.0, 0.0], [0.5, 0.0]])
    goals = np.array([[0.25, 0.6], [3.0, 3.0]])
    traj = run_episode(GreedyController(CFG), starts, goals, CFG)
    assert metrics.completion_rate(traj[-1], goals, R) == 0.5
    assert metrics.collisions(traj, R) > 0


def test_run_episode_checks_the_controller_output():
    class Broken(Controller):
        def act(self, pos, vel, goals, obs):
            return np.zeros((len(pos), 3))
    with pytest.raises(ValueError, match="returned shape"):
        run_episode(Broken(), np.zeros((2, 2)), np.ones((2, 2)), CFG, steps=2)
    with pytest.raises(NotImplementedError, match="act"):
        run_episode(Controller(), np.zeros((2, 2)), np.ones((2, 2)), CFG, steps=1)


def test_controllers_receive_the_shared_observation():
    seen = []

    class Recorder(Controller):
        def act(self, pos, vel, goals, obs):
            seen.append(obs)
            return np.zeros_like(pos)
    run_episode(Recorder(), np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 1.0]]), CFG, steps=3)
    assert len(seen) == 3 and seen[0].shape == (2, 4 + 4 * CFG.k_nearest)
    np.testing.assert_allclose(seen[0][0, 4:6], [0.0, 1.0])


def test_local_assignment_with_everyone_sensed_is_the_optimal_assignment():
    from lgpf_sim.world.baselines import local_assignment, sensed_neighbours
    rng = np.random.default_rng(3)
    pos = poisson_disc(8, 4.5 * R, 3.0, rng)
    goals = poisson_disc(8, 4.5 * R, 3.0, rng)
    chosen = local_assignment(pos, goals, sensed_neighbours(pos, 7, np.inf))
    np.testing.assert_array_equal(chosen, optimal_assignment(pos, goals))


def test_local_assignment_sees_only_the_sensed_robots():
    from lgpf_sim.world.baselines import local_assignment, sensed_neighbours
    # two robots far apart, one goal between them nearer to robot 0: with nothing sensed both pick it;
    # sensing each other, only the nearer robot keeps it (the other has no goal left)
    pos = np.array([[-2.0, 0.0], [2.5, 0.0]])
    goals = np.array([[0.0, 0.0]])
    blind = sensed_neighbours(pos, 5, sensing_radius=1.0)
    assert [len(n) for n in blind] == [0, 0]
    np.testing.assert_array_equal(local_assignment(pos, goals, blind), [0, 0])
    np.testing.assert_array_equal(local_assignment(pos, goals, sensed_neighbours(pos, 5, np.inf)), [0, -1])


def test_local_orca_reaches_goals_on_an_easy_case_without_collisions():
    from lgpf_sim.world.baselines import LocalOrcaController
    starts = np.array([[-1.0, -1.0], [1.0, -1.0], [0.0, 1.5]])
    goals = np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, -1.5]])
    traj = run_episode(LocalOrcaController(CFG), starts, goals, CFG, steps=150)
    assert metrics.completion_rate(traj[-1], goals, R) == 1.0
    assert metrics.collisions(traj, R) == 0


def test_free_goal_orca_heads_for_the_nearest_goal_no_sensed_robot_holds():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    cfg = CFG.replace(sensing_radius=2.0)
    ctrl = FreeGoalOrcaController(cfg)
    pos = np.array([[0.0, 0.0], [0.5, 0.0], [-2.9, -2.9]])
    goals = np.array([[0.5, 0.02], [-1.0, 0.0], [2.9, 2.9]])
    # robot 0 is nearest to goal 0, but robot 1 (sensed) holds it: robot 0 heads for goal 1;
    # robot 1 keeps goal 0 (it does not sense itself); robot 2 senses nobody and takes its nearest
    np.testing.assert_allclose(ctrl.targets(pos, np.zeros_like(pos), goals), goals[[1, 0, 1]])
    far = FreeGoalOrcaController(CFG.replace(sensing_radius=0.3))      # robot 1 not sensed by robot 0 now
    np.testing.assert_allclose(far.targets(pos, np.zeros_like(pos), goals)[0], goals[0])


def test_free_goal_orca_forms_an_easy_case_without_collisions():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    # two robots race for the same nearest goal; the one that arrives holds it and the other, which
    # senses it there, turns to the goal left free (an exact tie would stall both: see the class)
    starts = np.array([[-1.0, -1.0], [0.8, -1.1], [0.0, 1.5]])
    goals = np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, -1.5]])
    traj = run_episode(FreeGoalOrcaController(CFG.replace(sensing_radius=2.5)), starts, goals, CFG, steps=150)
    assert metrics.completion_rate(traj[-1], goals, R) == 1.0
    assert metrics.collisions(traj, R) == 0


def test_a_radius_margin_keeps_the_decentralized_orcas_further_apart():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    # robot 0 holds the middle goal; robot 1, whose nearest goal that is, passes it for the far one
    starts = np.array([[0.0, 0.0], [-1.5, 0.02]])
    goals = np.array([[0.0, 0.0], [1.5, 0.0]])
    cfg = CFG.replace(sensing_radius=2.5)

    def closest(margin):
        traj = run_episode(FreeGoalOrcaController(cfg, radius_margin=margin), starts, goals, cfg, steps=200)
        assert metrics.completion_rate(traj[-1], goals, R) == 1.0
        return float(np.linalg.norm(traj[:, 0] - traj[:, 1], axis=1).min())
    plain, wide = closest(0.0), closest(0.5)
    assert plain >= 2 * R and wide > plain + 0.3 * R and wide >= 2 * R * 1.4, (plain, wide)
    with pytest.raises(ValueError, match="radius_margin"):
        FreeGoalOrcaController(cfg, radius_margin=-0.1)


def test_a_stalled_robot_squeezes_between_seated_neighbours_without_pushing_them_off():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    # robot 0 stands still off every goal, its free goal ahead; three robots sit on their goals 2.33 R from
    # it: closer than the clearance 2 R x 1.2, farther than R x 1.2 + R
    pos = np.array([[0.0, 0.0], [-0.35, 0.0], [0.35, 0.0], [0.0, -0.35]])
    goals = np.array([[0.0, 1.0], [-0.35, 0.0], [0.35, 0.0], [0.0, -0.35]])
    cfg = CFG.replace(sensing_radius=4.0)

    def offsets(stall_margin):
        ctrl = FreeGoalOrcaController(cfg, radius_margin=0.2, stall_margin=stall_margin)
        ctrl.reset(pos, goals)
        return ctrl.act(pos.copy(), np.zeros_like(pos), goals, None)
    plain, squeezing = offsets(None), offsets(0.0)
    assert plain[0, 1] > 0.5 and squeezing[0, 1] > 0.5          # robot 0 drives for its goal either way
    assert np.abs(plain[1:]).max() > 0.05                       # the clearance pushes the seated ones off
    assert np.abs(squeezing[1:]).max() < 1e-6                   # the squeezing robot leaves them be
    with pytest.raises(ValueError, match="stall_margin"):
        FreeGoalOrcaController(cfg, stall_margin=-0.1)


def test_free_goal_orca_on_sensed_memory_does_not_turn_back_to_a_goal_it_saw_held():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    goals = np.array([[0.5, 0.0], [-2.0, 0.0]])
    seen, away = np.array([[0.0, 0.0], [0.5, 0.0]]), np.array([[-0.6, 0.0], [0.5, 0.0]])
    for observation, heads_for in (("sensed_memory", [-2.0, 0.0]), ("sensed_velocities", [0.5, 0.0])):
        teacher = FreeGoalOrcaController(WorldConfig(observation=observation, sensing_radius=1.0))
        teacher.reset(seen, goals)
        teacher.act(seen, np.zeros((2, 2)), goals, None)
        np.testing.assert_allclose(teacher.targets(away, np.zeros((2, 2)), goals)[0], heads_for)
        teacher.reset(seen, goals)     # a new episode: nothing remembered
        np.testing.assert_allclose(teacher.targets(away, np.zeros((2, 2)), goals)[0], [0.5, 0.0])


def test_a_stalled_robot_turns_its_preferred_velocity_and_a_moving_one_does_not():
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    # robot 0 far below its free goal, nobody near it; robot 1 seated on its goal far away
    pos = np.array([[0.0, -2.0], [2.5, 2.5]])
    goals = np.array([[0.0, 2.0], [2.5, 2.5]])
    cfg = CFG.replace(sensing_radius=4.0)

    def offset(stall_turn, vel):
        ctrl = FreeGoalOrcaController(cfg, stall_turn=stall_turn)
        ctrl.reset(pos, goals)
        return ctrl.act(pos.copy(), np.asarray(vel, float), goals, None)[0]
    still, moving = [[0.0, 0.0], [0.0, 0.0]], [[0.0, 0.5], [0.0, 0.0]]
    straight = offset(None, still)
    assert straight[1] > 0.5 and abs(straight[0]) < 1e-6                  # straight up for the goal
    clockwise, counter = offset(-45.0, still), offset(30.0, still)
    assert clockwise[1] > 0.5 and clockwise[0] > 0.5                      # stalled: turned to the right
    assert counter[1] > 0.5 and counter[0] < -0.3                         # and to the left
    np.testing.assert_allclose(offset(-45.0, moving), offset(None, moving))   # moving: not stalled, not turned
    with pytest.raises(ValueError, match="stall_turn"):
        FreeGoalOrcaController(cfg, stall_turn=270)


@pytest.mark.parametrize("observation", ["sensed_velocities", "sensed_memory", "sensed_claims"])
def test_free_goal_orca_acts_the_same_on_a_callers_observation_of_a_world_it_reads(observation):
    """The imitation rollouts hand the teacher the observation they just made (reads): its actions over an
    episode must be those it takes observing the state itself, memory included."""
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    from lgpf_sim.world.dynamics import mpe_step
    from lgpf_sim.world.episodes import episode_sets
    from lgpf_sim.world.observation import WorldObserver
    cfg = WorldConfig(observation=observation, sensing_radius=1.5)
    (_, starts, goals), = episode_sets(12, 1, cfg, 5)
    own, fed = (FreeGoalOrcaController(cfg, radius_margin=0.2, stall_margin=0.0, stall_turn=-45.0) for _ in "ab")
    assert fed.reads(cfg)
    assert not fed.reads(cfg.replace(sensing_radius=2.0)) and not fed.reads(cfg.replace(observation="paper"))
    assert not fed.reads(cfg.replace(radius=0.2))   # held flags depend on R
    for other in {"sensed_velocities", "sensed_memory", "sensed_claims", "sensed_assigned"} - {observation}:
        assert not fed.reads(cfg.replace(observation=other)) or {observation, other} == {"sensed", "sensed_velocities"}
    observer = WorldObserver(cfg)
    pos, vel = np.array(starts, float), np.zeros((12, 2))
    own.reset(pos, goals)
    fed.reset(pos, goals)
    for _ in range(60):
        seen = observer.observe(pos, vel, goals)
        u = own.act(pos, vel, goals, seen)
        np.testing.assert_array_equal(fed.act(pos, vel, goals, seen, sensed=seen), u)
        pos, vel = mpe_step(pos, vel, np.clip(u, -1, 1), cfg)


def test_free_goal_orca_heads_for_the_nearest_free_goal_in_an_assigning_world():
    """In a sensed_assigned world (the default at K <= 100) the observation's slot is the assignment's goal; the
    free-goal baseline keeps its own rule, sensed/4's nearest unclaimed goal, and acts as in a sensed_claims world."""
    from lgpf_sim.world.baselines import FreeGoalOrcaController
    from lgpf_sim.world.controllers import run_episode
    from lgpf_sim.world.episodes import episode_sets
    claims = WorldConfig(observation="sensed_claims", sensing_radius=4.0)
    assigned = claims.replace(observation="sensed_assigned")
    (_, starts, goals), = episode_sets(20, 1, claims, 3)
    in_assigned = FreeGoalOrcaController(assigned)
    assert in_assigned.observer.cfg.observation == "sensed_claims" and not in_assigned.reads(assigned)
    np.testing.assert_array_equal(run_episode(in_assigned, starts, goals, assigned, steps=40),
                                  run_episode(FreeGoalOrcaController(claims), starts, goals, claims, steps=40))
