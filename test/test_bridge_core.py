"""Unit tests of the ROS-free bridge core: scaling, the 0.1 s halt, cmd_vel driving, the watchdog,
observations built with lgpf_sim.world.observation.observe."""
import dataclasses
import math

import numpy as np
import pytest

from lgpf_robot_bridge.core import (BridgeConfig, BridgeCore, TargetCommand, VelocityCommand,
                                    velocity_offset_to_target)
from lgpf_sim.world.observation import observe


def test_offset_scaled_by_gain_and_clipped_to_arena():
    np.testing.assert_allclose(velocity_offset_to_target([1.0, -1.0], [0.5, -1.0], 0.4), [1.2, -1.4])
    np.testing.assert_allclose(velocity_offset_to_target([2.8, 0.0], [1.0, 1.0], 0.5, half_width=3.0,
                                                         radius=0.15), [2.85, 0.5])


def test_target_relative_to_tracked_pose_then_halt_after_0_1_s():
    core = BridgeCore(BridgeConfig(robots=2, gain=0.5, halt_after=0.1))
    core.on_pose(1, 10.0, 0.3, -0.2)
    (cmd,) = core.on_offset(1, 10.0, 1.0, -0.5)
    assert isinstance(cmd, TargetCommand) and not cmd.halt
    assert (cmd.robot, cmd.x, cmd.y) == (1, pytest.approx(0.8), pytest.approx(-0.45))
    core.on_pose(1, 10.05, 0.5, -0.3)
    assert core.tick(10.09) == []
    (halt,) = core.tick(10.1)
    assert halt.halt and (halt.x, halt.y) == (0.5, -0.3)    # halted where it is tracked now
    assert core.tick(10.2) == []                            # one halt per target


def test_new_offset_restarts_the_halt_window():
    core = BridgeCore(BridgeConfig(robots=1, halt_after=0.1))
    core.on_pose(0, 0.0, 0.0, 0.0)
    core.on_offset(0, 0.0, 1.0, 0.0)
    core.on_pose(0, 0.08, 0.01, 0.0)
    core.on_offset(0, 0.08, 1.0, 0.0)
    assert core.tick(0.12) == []
    assert core.tick(0.18)[0].halt


def test_halt_disabled_with_zero():
    core = BridgeCore(BridgeConfig(robots=1, halt_after=0.0))
    core.on_pose(0, 0.0, 0.0, 0.0)
    core.on_offset(0, 0.0, 1.0, 0.0)
    for t in np.arange(0.01, 0.4, 0.01):
        core.on_pose(0, t, 0.0, 0.0)
        assert core.tick(t) == []


def test_offset_ignored_without_fresh_pose():
    core = BridgeCore(BridgeConfig(robots=1, pose_timeout=0.5))
    assert core.on_offset(0, 0.0, 1.0, 0.0) == []
    core.on_pose(0, 0.0, 0.0, 0.0)
    assert core.on_offset(0, 1.0, 1.0, 0.0) == []
    assert core.on_offset(0, 0.2, float("nan"), 0.0) == []
    assert core.dropped_offsets == 3


def test_watchdog_halts_on_stale_commands_and_stale_poses():
    cfg = BridgeConfig(robots=2, halt_after=0.0, command_timeout=0.3, pose_timeout=0.3)
    core = BridgeCore(cfg)
    for i in range(2):
        core.on_pose(i, 0.0, float(i), 0.0)
        core.on_offset(i, 0.0, 0.5, 0.0)
    t = 0.0
    halts = []
    while t < 1.0:
        t = round(t + 0.05, 3)
        core.on_pose(0, t, 0.0, 0.0)                      # robot 0 tracked, its policy silent
        core.on_offset(1, t, 0.5, 0.0)                    # robot 1 commanded, tracking lost
        halts += [(t, c) for c in core.tick(t)]
    assert [(c.robot, c.reason) for _, c in halts] == [(0, "watchdog: command stale"),
                                                       (1, "watchdog: pose stale")]
    assert all(c.halt and isinstance(c, TargetCommand) for _, c in halts)
    assert 0.3 < halts[0][0] <= 0.4 and 0.3 < halts[1][0] <= 0.4
    assert core.status(t)["stale"] == {"robot_0": "command stale", "robot_1": "pose stale"}
    core.set_goals([[0.0, 1.0]])
    ids, obs = core.observations(t)
    assert ids == [0] and obs.shape == (1, 24)
    # robot 1, though its pose is stale, stays an obstacle in robot 0's observation
    np.testing.assert_allclose(obs[0, 4 + 10:4 + 12], [1.0, 0.0])
    core.on_offset(0, t, 0.1, 0.0)                        # a fresh command clears the watchdog
    assert "robot_0" not in core.status(t)["stale"]


def test_observations_are_lgpf_sim_observe_of_tracked_poses():
    rng = np.random.default_rng(0)
    cfg = BridgeConfig(robots=6, velocity_smoothing=1.0, k_nearest=3)
    core = BridgeCore(cfg)
    p0, p1 = rng.uniform(-2, 2, (6, 2)), rng.uniform(-2, 2, (6, 2))
    for i in range(6):
        core.on_pose(i, 1.0, *p0[i])
        core.on_pose(i, 1.1, *p1[i])
    goals = np.array([[2.5, 2.5], [-2.5, 2.5], [2.5, -2.5], [-2.5, -2.5]])  # away from every robot
    core.set_goals(goals)
    ids, obs = core.observations(1.1)
    assert ids == list(range(6))
    np.testing.assert_allclose(obs, observe(p1, (p1 - p0) / 0.1, goals, 3), rtol=1e-5, atol=1e-5)
    assert core.completion() == 0.0
    core.on_pose(0, 1.2, *goals[2])
    assert core.completion() == pytest.approx(0.25)


def test_cmd_vel_mode_drives_to_target_then_publishes_zero():
    cfg = BridgeConfig(robots=1, mode="cmd_vel", gain=0.3, halt_after=0.1)
    core = BridgeCore(cfg)
    x, y, yaw, t = 0.0, 0.0, 0.5, 0.0
    core.on_pose(0, t, x, y, yaw)
    (first,) = core.on_offset(0, t, 1.0, 0.0)
    assert isinstance(first, VelocityCommand) and first.linear > 0
    commands = [first]
    while t < 0.2:
        v, w = commands[-1].linear, commands[-1].angular
        dt = 0.01
        x, y, yaw, t = x + v * math.cos(yaw) * dt, y + v * math.sin(yaw) * dt, yaw + w * dt, round(t + dt, 3)
        core.on_pose(0, t, x, y, yaw)
        out = core.tick(t)
        if out:
            commands.append(out[-1])
        if out and out[-1].halt:
            halt_time = t
            break
    assert commands[-1].halt and commands[-1].linear == 0.0 and commands[-1].angular == 0.0
    assert halt_time == pytest.approx(0.1, abs=0.011)
    assert x > 0.03 and abs(y) < x                    # moved towards (0.3, 0)


@pytest.mark.parametrize("bad", [dict(robots=0), dict(mode="teleport"), dict(gain=-1.0),
                                 dict(halt_after=-0.1), dict(pose_timeout=0.0), dict(radius=5.0)])
def test_bad_parameters_raise_readable_errors(bad):
    with pytest.raises(ValueError, match=next(iter(bad)) if "radius" not in bad else "room"):
        BridgeConfig(**bad)


def test_one_robot_mode_tracks_every_robot_but_drives_its_own():
    core = BridgeCore(BridgeConfig(robots=3, robot_id=1, pose_timeout=0.5, command_timeout=0.5, assist=False))
    for i, x in enumerate((-1.0, 0.0, 1.0)):
        core.on_pose(i, 0.0, x, 0.0)
    core.set_goals([[0.0, 1.0], [1.0, 1.0], [-1.0, 1.0]])
    ids, obs = core.observations(0.1)
    assert ids == [1]                                        # its own robot's observation only ...
    all_pos = np.array([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    expected = observe(all_pos, np.zeros((3, 2)), core.goals, 5)[1]
    np.testing.assert_allclose(obs[0], expected, atol=1e-6)   # ... built over every tracked robot
    (cmd,) = core.on_offset(1, 0.1, 1.0, 0.0)
    assert cmd.robot == 1
    with pytest.raises(IndexError, match="not driven"):
        core.on_offset(0, 0.1, 1.0, 0.0)
    # the others' poses go stale: only its own robot is watched and halted
    core.on_pose(1, 0.9, 0.0, 0.0)
    core.on_offset(1, 0.9, 0.0, 0.0)
    assert [c.reason for c in core.tick(1.0)] == ["halt after 0.10 s"]   # robot 1 fresh; 0 and 2 not ours
    (halt,) = core.tick(1.5)
    assert halt.robot == 1 and halt.reason == "watchdog: pose stale"
    assert core.untracked(1.5) == [0, 1, 2]


def test_one_robot_mode_rejects_a_robot_id_outside_the_swarm():
    with pytest.raises(ValueError, match="robot_id must be -1"):
        BridgeConfig(robots=3, robot_id=3)
    core = BridgeCore(BridgeConfig(robots=3, robot_id=0))
    with pytest.raises(ValueError, match="robot_id cannot change"):
        core.reconfigure(BridgeConfig(robots=3, robot_id=1))


def test_one_robot_mode_assists_only_robots_whose_policies_speak():
    """Robot 0 (this bridge's) is stranded off every goal; robot 1, halted 0.3 from the free goal, is tracked
    but its policy is silent: the assist must take robot 0, not robot 1. Once robot 1's offsets are heard
    it speaks, and being nearer it is the one the assist takes."""
    def stranded(peer_speaks):
        core = BridgeCore(BridgeConfig(robots=2, robot_id=0, assist=True, assist_patience=0.0,
                                       command_timeout=0.5, halt_after=0.0))
        core.set_goals([[1.0, 0.0]])
        for t in np.arange(0.0, 1.0, 0.1):
            core.on_pose(0, t, -1.0, 0.0)
            core.on_pose(1, t, 1.3, 0.0)
            if peer_speaks:
                core.on_peer_offset(1, t)
            (cmd,) = core.on_offset(0, t, 0.0, 0.0)
        return cmd.x - (-1.0)   # how far robot 0's target moved towards the goal (the policy said 0)
    assert stranded(peer_speaks=False) > 0.05
    assert stranded(peer_speaks=True) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(IndexError, match="driven by this bridge"):
        BridgeCore(BridgeConfig(robots=2, robot_id=0)).on_peer_offset(0, 0.0)


def test_the_bridge_computes_the_observation_its_parameters_name():
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import observe_sensed, sensed_obs_dim
    core = BridgeCore(BridgeConfig(robots=3, observation="sensed", sensing_radius=1.0))
    for i, (x, y) in enumerate([(0.0, 0.0), (0.5, 0.0), (2.0, 1.0)]):
        core.on_pose(i, 0.0, x, y)
        core.on_pose(i, 0.05, x, y)
    core.set_goals(np.array([[0.5, 0.0], [-1.0, 0.0], [1.0, 1.0]]))
    ids, obs = core.observations(0.05)
    assert ids == [0, 1, 2] and obs.shape == (3, sensed_obs_dim(5))
    _, pos, vel = core.tracked()
    expected = observe_sensed(pos, vel, core.goals, 5, radius=0.15, half_width=3.0, sensing_radius=1.0)
    np.testing.assert_allclose(obs, expected, atol=1e-6)
    assert core.world == WorldConfig(observation="sensed", sensing_radius=1.0)
    with pytest.raises(ValueError, match="observation must be one of"):
        BridgeConfig(observation="lidar")


def test_a_remembering_bridge_keeps_what_its_robots_saw_held_between_steps():
    from lgpf_sim.world.sensed_observation import sensed_layout
    core = BridgeCore(BridgeConfig(robots=2, observation="sensed_memory", sensing_radius=1.0))
    goals = np.array([[0.5, 0.0], [-2.0, 0.0]])
    core.set_goals(goals)
    free = sensed_layout(5, velocities=True)["free_rel"]

    def robot_0_free_goal(t, x0, x1):
        core.on_pose(0, t, x0, 0.0)
        core.on_pose(1, t, x1, 0.0)
        _, obs = core.observations(t)
        return obs[0, free]
    np.testing.assert_allclose(robot_0_free_goal(0.0, 0.0, 0.5), [-2.0, 0.0], atol=1e-6)   # robot 1 holds goal 0
    # robot 0 backs off until robot 1 is out of its sensing radius: goal 0 stays known held
    np.testing.assert_allclose(robot_0_free_goal(0.1, -0.6, 0.5), [-1.4, 0.0], atol=1e-6)
    # a parameter change outside the observation (ros2 param set gain ...) keeps the memory; a new sensing
    # radius is a new observation, which starts from what the robots sense now
    core.reconfigure(dataclasses.replace(core.cfg, gain=core.cfg.gain * 0.5))
    np.testing.assert_allclose(robot_0_free_goal(0.15, -0.6, 0.5), [-1.4, 0.0], atol=1e-6)
    core.reconfigure(dataclasses.replace(core.cfg, sensing_radius=0.9))
    np.testing.assert_allclose(robot_0_free_goal(0.17, -0.6, 0.5), [1.1, 0.0], atol=1e-6)
    core.set_goals(goals + 0.01)    # new goals: nothing is remembered of the old ones
    np.testing.assert_allclose(robot_0_free_goal(0.2, -0.6, 0.5), [1.11, 0.01], atol=1e-6)
