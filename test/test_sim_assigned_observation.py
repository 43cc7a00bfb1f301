"""The sensed/5 observation (observation_kinds' sensed_assigned): sensed/3's layout with the free-goal slot from
each robot's neighbourhood assignment (lgpf_sim.world.assignment), the assignment restricted to each group's
candidate goals choosing what the full version chooses, and the shipped actor declaring it
(imitation_assigned), which the policy node runs on numpy alone and refuses against another world."""
import subprocess

import numpy as np
import pytest
from helpers import PYTHON, REPO

from lgpf_policy.checkpoint import CheckpointMismatch, default_checkpoint, load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_policy.evaluate import episode_sets
from lgpf_sim.world.assignment import neighbourhood_assignment, neighbourhood_assignment_dense
from lgpf_sim.world.config import WorldConfig, deployed_world
from lgpf_sim.world.controllers import run_episode
from lgpf_sim.world.observation import WorldObserver, observe_world
from lgpf_sim.world.observation_kinds import KINDS

KIND = KINDS["sensed_assigned"]
CFG = deployed_world().replace(observation="sensed_assigned", sensing_radius=4.0)


def team(k, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.5, 2.5, (k, 2)), rng.normal(0, 0.3, (k, 2)), rng.uniform(-2.5, 2.5, (k, 2))


class Checked(PolicyController):
    """The shipped sensed/5 actor, checking every step that the observer's choices (the candidate-goal
    assignment) are the full assignment's from the same memory and previous choices."""

    def __init__(self, cfg):
        super().__init__("imitation_assigned", cfg)
        self.steps = self.different = 0

    def act(self, pos, vel, goals, obs):
        previous = None if self.observer._previous is None else self.observer._previous.copy()
        u = super().act(pos, vel, goals, obs)
        full = neighbourhood_assignment_dense(pos, goals, self.observer._memory, self.world.radius,
                                              self.world.sensing_radius, previous, KIND.keep)
        self.steps += 1
        self.different += int((full != self.observer._previous).sum())
        return u


@pytest.mark.parametrize("robots", [10, 20, 30])
def test_the_candidate_goals_give_the_full_assignments_choices_on_lgpf_evals_episodes(robots):
    cfg = CFG.replace(observation="sensed_claims").for_robots(robots, 30)   # the controller's own sensed/5
    controller = Checked(cfg)
    for _, starts, goals in episode_sets(robots, 3, cfg, ["a heart"] if robots == 30 else None, 4242):
        controller.reset(starts, goals)
        run_episode(controller, starts, goals, cfg, steps=40)
    assert controller.steps == 120 and controller.different == 0


def test_many_held_goals_near_a_group_widen_its_candidates():
    # 40 goals in a row, all but the last remembered held by robots robot 0 does not sense: its group's nearest
    # open goal is the far one, found only once the search widens past the held ones
    goals = np.stack([np.linspace(0.0, 3.9, 40), np.zeros(40)], axis=1)
    pos = np.array([[0.0, 0.5], [0.3, 0.5]])
    held = np.ones((2, 40), dtype=bool)
    held[:, -1] = held[:, 0] = False
    got = neighbourhood_assignment(pos, goals, held, 0.15, 4.0)
    np.testing.assert_array_equal(got, neighbourhood_assignment_dense(pos, goals, held, 0.15, 4.0))
    assert sorted(got) == [0, 39]


def test_the_slot_is_the_assignments_goal_and_the_rest_is_sensed_memorys():
    pos, vel, goals = team(12)
    obs = observe_world(pos, vel, goals, CFG)
    plain = observe_world(pos, vel, goals, CFG.replace(observation="sensed_memory"))
    slots = KIND.slots(CFG.k_nearest)
    free = np.zeros(obs.shape[1], dtype=bool)
    free[slots["free_rel"]] = free[slots["free_exists"]] = True
    np.testing.assert_array_equal(obs[:, ~free], plain[:, ~free])
    held = np.zeros((12, 12), dtype=bool)   # nobody is within R of a goal: none held
    chosen = neighbourhood_assignment(pos, goals, held, CFG.radius, CFG.sensing_radius)
    np.testing.assert_allclose(obs[:, slots["free_rel"]], goals[chosen] - pos)
    assert (obs[:, slots["free_exists"]] == 1).all()


def test_the_observer_keeps_each_robots_choice_until_the_goals_change():
    pos, vel, goals = team(12, seed=1)
    observer = WorldObserver(CFG)
    observer.observe(pos, vel, goals)
    first = observer._previous.copy()
    assert (first >= 0).all()
    observer.observe(pos, vel, goals)
    np.testing.assert_array_equal(observer._previous, first)   # the same state: the same choices
    # a batch resets one world: its choices are forgotten, the other's kept
    batch = WorldObserver(CFG)
    batch.observe(pos[None].repeat(2, 0), vel[None].repeat(2, 0), goals[None].repeat(2, 0))
    batch.reset(env_ids=np.array([1]))
    assert (batch._previous[1] == -1).all() and (batch._previous[0] == first).all()
    observer.reset()
    assert observer._previous is None


def test_the_shipped_sensed5_actor_declares_the_kind_and_its_keep_and_is_the_kinds_default():
    actor = load_actor("imitation_assigned", cfg=deployed_world(10))   # sensed/5 at the shipped 8 m
    assert actor.observation == KIND.spec == "sensed/5" and actor.spec["obs_layout"] == KIND.layout
    assert f"times {1 - KIND.keep:g}" in actor.spec["obs_layout"]
    assert default_checkpoint(10, observation="sensed_assigned") == "imitation_assigned"
    assert default_checkpoint(10, observation="sensed_claims") == "imitation_claims"   # the default stays
    with pytest.raises(CheckpointMismatch, match="computes the 'sensed_claims' observation but the actor reads "
                                                 "sensed/5"):
        load_actor("imitation_assigned", cfg=CFG.replace(observation="sensed_claims"))
    with pytest.raises(CheckpointMismatch, match="reads sensed/4"):
        load_actor("imitation_claims", cfg=CFG)


def test_a_policy_node_refuses_the_sensed5_actor_against_a_sensed4_world_and_runs_it_on_numpy_alone():
    refused = subprocess.run([PYTHON, "-m", "lgpf_policy.policy_node", "--ros-args", "-p", "robot_id:=0", "-p",
                              "checkpoint:=imitation_assigned", "-p", "observation:=sensed_claims", "-p",
                              "sensing_radius:=4.0"], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2, refused.stdout + refused.stderr
    assert "the actor reads sensed/5" in refused.stdout + refused.stderr
    code = ("import sys, numpy as np, lgpf_policy.policy_node; from lgpf_policy.checkpoint import load_actor; "
            "from lgpf_sim.world.config import deployed_world; from lgpf_sim.world.observation import WorldObserver; "
            "cfg = deployed_world(); "
            "rng = np.random.default_rng(0); p = rng.uniform(-2, 2, (10, 2)); "
            "u = load_actor('imitation_assigned', cfg=cfg).offset(WorldObserver(cfg).observe(p, 0 * p, p[::-1] + 0.5)); "
            "sys.exit(1 if 'torch' in sys.modules or u.shape != (10, 2) else 0)")
    assert subprocess.run([PYTHON, "-c", code], cwd=REPO).returncode == 0, "the sensed/5 path imported torch"


# CI36's link-cut episode (test_multihost): robot 3's host cut off, its pose still tracked where its bridge halted
# it, 0.45 m off goal 1; the nine others re-planned onto these nine goals. Poses 56 s and 60 s after the re-plan.
CUT_GOALS = [[2.3, -0.15], [1.691, 1.52], [0.151, 2.409], [-1.6, 2.102], [-2.742, 0.739], [-2.742, -1.039],
             [-1.6, -2.402], [0.151, -2.709], [1.691, -1.82]]
CUT_POSES = {56: [[-1.602, -2.405], [0.157, -2.694], [2.309, -0.113], [2.091, 1.729], [-2.756, 0.788],
                  [1.636, 1.474], [1.708, -1.784], [0.092, 2.356], [-1.979, 1.902], [-2.729, -1.053]],
             60: [[-1.621, -2.404], [0.157, -2.727], [2.341, -0.149], [2.091, 1.729], [-2.786, 0.759],
                  [1.652, 1.479], [1.685, -1.854], [0.109, 2.339], [-1.999, 1.914], [-2.767, -1.038]]}


def _form_around_a_silent_robot(poses, members, steps=600):
    from lgpf_sim.world.dynamics import mpe_step
    world = deployed_world(10)
    actor, observer = load_actor(default_checkpoint(10)), WorldObserver(world)
    goals, pos = np.array(CUT_GOALS), np.array(poses, dtype=float)
    vel = np.zeros_like(pos)
    for _ in range(steps):
        u = actor.offset(observer.observe(pos, vel, goals, members=members)).astype(np.float64)
        u[3] = 0.0                     # robot 3's bridge halted it: it stands
        pos, vel = mpe_step(pos, vel, u, world)
    return int(sum(np.hypot(*(pos - g).T).min() < world.radius for g in goals))


@pytest.mark.parametrize("at", sorted(CUT_POSES))
def test_a_silent_robot_at_the_edge_of_sensing_range_keeps_no_robot_off_its_goal(at):
    # counted in, robot 3 (3.9-4.1 m from robot 8, the sensing radius of then, 4 m) turned robot 8's assignment from goal 3
    # to a shift of the whole side whenever it came into range and back when it left: 8 of 9 for good
    # (benchmarks/silent_robot_replay.py on CI36's events); left out, the nine form
    planned = np.ones(10, bool)
    planned[3] = False
    assert _form_around_a_silent_robot(CUT_POSES[at], members=planned) == 9
