"""Unit tests of SimWorld, the ROS-free core the sim node steps: commands, holding still, the diff-drive
robots' position control, metrics per goal set."""
import numpy as np
import pytest

from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.diff_drive import DiffDriveParams
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.metrics import collisions, inter_agent_distance
from lgpf_sim.world.observation import observe
from lgpf_sim.node.sim_world import DiffDriveConfig, SimWorld

CFG = WorldConfig()


def test_holonomic_step_is_mpe_and_silent_robots_hold_still():
    world = SimWorld(CFG, [[0.0, 0.0], [1.0, 1.0]], command_timeout=0.25)
    world.set_offset(0, [1.0, 0.0])
    world.set_offset(1, [0.0, -1.0])
    world.step()
    pos, vel = mpe_step(np.array([[0.0, 0.0], [1.0, 1.0]]), np.zeros((2, 2)), np.array([[1.0, 0.0], [0.0, -1.0]]), CFG)
    np.testing.assert_allclose(world.pos, pos)
    np.testing.assert_allclose(world.vel, vel)
    world.set_offset(0, [1.0, 0.0])            # robot 0 keeps being commanded, robot 1 goes silent
    for _ in range(3):
        world.step()
        world.set_offset(0, [1.0, 0.0])
    assert world.fresh().tolist() == [True, False]
    held = world.pos[1].copy()
    world.step()
    np.testing.assert_array_equal(world.pos[1], held)
    np.testing.assert_array_equal(world.vel[1], [0.0, 0.0])
    assert world.pos[0, 0] > 0.3


def test_observations_and_metrics_of_the_current_goal_set():
    world = SimWorld(CFG, [[0.0, 0.0], [0.2, 0.0], [2.0, 2.0]])
    goals = np.array([[0.0, 0.0], [2.0, 2.05], [-2.0, -2.0]])
    world.set_goals(goals)
    np.testing.assert_allclose(world.observations(), observe(world.pos, world.vel, goals, 5), atol=1e-6)
    trajectory = []
    for _ in range(5):
        world.step()
        trajectory.append(world.pos.copy())
    m = world.metrics()
    assert m["steps"] == 5 and m["completion"] == pytest.approx(2 / 3)
    assert m["collisions"] == collisions(np.array(trajectory), CFG.radius) == 5
    assert m["inter_agent_distance"] == pytest.approx(inter_agent_distance(np.array(trajectory), CFG.radius))
    assert m["time_to_formation"] == 5                     # never all three
    world.set_goals(goals[:2])
    assert world.metrics() == {}                           # a new goal set starts the metrics again
    world.step()
    assert world.metrics()["time_to_formation"] == 0


def test_diff_drive_robots_drive_to_targets_and_stop_without_one():
    dd = DiffDriveConfig(substep=0.02, robot=DiffDriveParams())
    world = SimWorld(CFG, [[0.0, 0.0], [1.0, 0.0]], dynamics="diff_drive", command_timeout=0.25, diff_drive=dd)
    assert world.step_dt == 0.02
    world.set_target(0, [0.0, 0.3])                        # 90 degrees to the left: turn, then drive
    for _ in range(100):
        world.step()
        world.set_target(0, [0.0, 0.3])
    assert np.hypot(*(world.pos[0] - [0.0, 0.3])) < 0.01
    np.testing.assert_array_equal(world.pos[1], [1.0, 0.0])  # never commanded: still
    world.set_target(1, [2.0, 0.0])
    for _ in range(30):                                     # no newer target: stops after the timeout
        world.step()
    assert 0.05 < world.pos[1, 0] - 1.0 < 0.25 * 0.5 + 0.01


def test_cmd_vel_input_respects_the_wheel_limit():
    dd = DiffDriveConfig(drive_input="cmd_vel")
    world = SimWorld(CFG, [[0.0, 0.0]], dynamics="diff_drive", diff_drive=dd)
    world.set_cmd_vel(0, 10.0, 0.0)                         # far beyond max_wheel_speed 0.5
    world.step()
    assert world.pos[0, 0] == pytest.approx(0.5 * dd.substep)


@pytest.mark.parametrize("kwargs, match", [
    (dict(dynamics="teleport"), "dynamics must be one of"),
    (dict(command_timeout=0.0), "command_timeout"),
    (dict(starts=[[5.0, 0.0]]), "inside the arena"),
    (dict(starts=np.zeros((0, 2))), "K >= 1"),
])
def test_bad_settings_raise_readable_errors(kwargs, match):
    starts = kwargs.pop("starts", [[0.0, 0.0]])
    with pytest.raises(ValueError, match=match):
        SimWorld(CFG, starts, **kwargs)
    with pytest.raises(ValueError, match="drive_input"):
        DiffDriveConfig(drive_input="joystick")


def test_answered_means_a_command_since_the_last_step():
    world = SimWorld(CFG, [[0.0, 0.0], [1.0, 0.0]])
    assert world.answered().tolist() == [False, False]
    world.set_offset(1, [0.5, 0.0])
    assert world.answered().tolist() == [False, True]
    world.step()
    assert world.answered().tolist() == [False, False]


def test_a_remembering_world_keeps_what_robots_saw_held_until_new_goals():
    from lgpf_sim.world.sensed_observation import sensed_layout
    cfg = WorldConfig(observation="sensed_memory", sensing_radius=1.0)
    free = sensed_layout(cfg.k_nearest, velocities=True)["free_rel"]
    world = SimWorld(cfg, [[0.0, 0.0], [0.5, 0.0]])
    goals = np.array([[0.5, 0.0], [-2.0, 0.0]])
    world.set_goals(goals)
    np.testing.assert_allclose(world.observations()[0, free], [-2.0, 0.0], atol=1e-6)   # robot 1 holds goal 0
    while world.pos[0, 0] > -0.55:      # robot 0 backs off until robot 1 is beyond its sensing radius
        world.set_offset(0, [-0.2, 0.0])
        world.step()
    x0 = world.pos[0, 0]
    assert x0 > -0.7    # goal 0 is still the nearer one: only the memory keeps robot 0 from it
    np.testing.assert_allclose(world.observations()[0, free], [-2.0 - x0, 0.0], atol=1e-5)   # still known held
    world.set_goals(goals + [0.0, 0.01])
    np.testing.assert_allclose(world.observations()[0, free], [0.5 - x0, 0.01], atol=1e-5)   # new goals: forgotten


def test_a_silent_robot_is_an_obstacle_no_robot_plans_a_goal_for():
    # robot 1 stands off both goals, farther from each than robot 0: while it counts, robot 0's assigned goal is
    # the far one; silent for UNPLANNED_AFTER (no command since the goals came), it is planned for by no one
    from lgpf_sim.world.config import deployed_world
    world_cfg = deployed_world(2)
    world = SimWorld(world_cfg, [[0.5, 0.0], [-1.0, 0.0]], command_timeout=0.25)
    goals = np.array([[0.0, 0.0], [2.5, 0.0]])
    world.set_goals(goals)
    slot = world.observer.kind.slots(world_cfg.k_nearest)["free_rel"]

    def goal_of_robot_0():
        target = world.pos[0] + world.observations()[0, slot]
        return int(np.argmin(np.hypot(*(goals - target).T)))

    from lgpf_sim.world.assignment import UNPLANNED_AFTER
    assert goal_of_robot_0() == 1 and len(world.silent()) == 0
    while world.time < UNPLANNED_AFTER - 0.5:     # silent, for less than the base's loss_timeout: still counted
        world.set_offset(0, [0.0, 0.0])
        world.step()
    assert world.silent().tolist() == [1] and goal_of_robot_0() == 1
    while world.time < UNPLANNED_AFTER + 0.5:
        world.set_offset(0, [0.0, 0.0])
        world.step()
    assert goal_of_robot_0() == 0
    world.set_goals(goals + 0.1)                   # the base's re-plan: a dead robot stays silent through it
    goals = goals + 0.1
    assert world.silent().tolist() == [1] and goal_of_robot_0() == 0
