"""Unit tests of the ROS-free bridge core: scaling, the 0.1 s halt, cmd_vel driving, the watchdog,
observations built with lgpf_sim.world.observation.observe."""
import dataclasses
import math

import numpy as np
import pytest

from lgpf_robot_bridge.core import (BridgeConfig, BridgeCore, TargetCommand, VelocityCommand,
                                    velocity_offset_to_target)
from lgpf_sim.world.config import WorldConfig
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
    cfg = BridgeConfig(robots=2, halt_after=0.0, command_timeout=0.3, pose_timeout=0.3,
                       world=WorldConfig(observation="paper"))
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
    cfg = BridgeConfig(robots=6, velocity_smoothing=1.0, world=WorldConfig(k_nearest=3, observation="paper"))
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


def test_cmd_vel_mode_drives_to_target_then_ramps_to_zero_after_0_1_s():
    cfg = BridgeConfig(robots=1, mode="cmd_vel", gain=0.3, halt_after=0.1)
    core = BridgeCore(cfg)
    x, y, yaw, t = 0.0, 0.0, 0.5, 0.0
    core.on_pose(0, t, x, y, yaw)
    (first,) = core.on_offset(0, t, 1.0, 0.0)
    assert isinstance(first, VelocityCommand) and first.linear > 0
    commands, halt_time = [(t, first)], None
    while t < 0.6:
        v, w = commands[-1][1].linear, commands[-1][1].angular
        dt = 0.01
        x, y, yaw, t = x + v * math.cos(yaw) * dt, y + v * math.sin(yaw) * dt, yaw + w * dt, round(t + dt, 3)
        core.on_pose(0, t, x, y, yaw)
        out = core.tick(t)
        commands += [(t, c) for c in out]
        if out and out[-1].halt:
            halt_time = t
        if halt_time is not None and not out:
            break
    assert halt_time == pytest.approx(0.1, abs=0.011)
    last = commands[-1][1]
    assert (last.linear, last.angular) == (0.0, 0.0)               # ramped down to a standstill ...
    assert commands[-1][0] - halt_time <= cfg.max_wheel_speed / cfg.max_wheel_accel + 0.02   # ... in time
    assert within_base_limits(cfg, commands)
    assert x > 0.005 and abs(y) < x                                # moved towards (0.3, 0)


def wheels(cfg, command):
    half = 0.5 * cfg.wheel_base * command.angular
    return np.array([command.linear - half, command.linear + half])


def within_base_limits(cfg, commands, rest=True):
    """Every command within max_wheel_speed, and each reachable from the one before at max_wheel_accel
    (from a standstill for the first): a base with those limits executes them without clipping."""
    previous, last_t = np.zeros(2), None
    for t, c in commands:
        w = wheels(cfg, c)
        assert np.all(np.abs(w) <= cfg.max_wheel_speed + 1e-9), (t, c)
        step = 0.02 if last_t is None else max(t - last_t, 0.0)
        if not c.reason.startswith("watchdog"):
            assert np.all(np.abs(w - previous) <= cfg.max_wheel_accel * step + 1e-9), (t, c, previous)
        previous, last_t = w, t
    return True


def test_defaults_are_a_turtlebot_class_base():
    cfg = BridgeConfig()
    assert (cfg.wheel_base, cfg.max_wheel_speed) == (0.16, 0.22)
    assert cfg.max_wheel_accel <= 2.0                     # a torque-limited ~1 kg base reaches about 2 m/s^2
    assert cfg.wheel_base < 2 * cfg.world.radius                # the wheels fit inside the robot
    assert cfg.arrive_tolerance >= 0.01 and cfg.depart_tolerance > cfg.arrive_tolerance
    assert cfg.heading_resume < cfg.heading_tolerance


def goal_seeking_run(cfg, start, goal, seconds, noise=0.0, delay=0.0, seed=0, pose_rate=30.0, dither=0.0):
    """One robot behind the core in cmd_vel mode: a base that executes each command (the unicycle,
    exactly), a tracker publishing its pose with Gaussian noise (m per axis) and a delay, and a policy
    stand-in whose offset points at the goal from the tracked pose, at 10 Hz, plus `dither` x a random unit
    vector (what the shipped actor gives robots on their goals: |u| 0.5-0.8 in changing directions,
    benchmarks/results/bench_mujoco_bridge.txt). Returns (times, true poses, commands, completion per step)."""
    from lgpf_sim.world.diff_drive import diff_drive_step
    rng = np.random.default_rng(seed)
    core = BridgeCore(cfg)
    core.set_goals([goal])
    pose = np.array(start, dtype=float)
    dt, t, command = 0.01, 0.0, (0.0, 0.0)
    queue, next_pose, next_step = [], 0.0, 0.0
    times, poses, commands, completion = [], [], [], []
    while t < seconds - 1e-9:
        if t >= next_pose - 1e-9:              # the tracker samples the robot; the pose arrives after `delay`
            measured = pose[:2] + rng.normal(0.0, noise, 2) if noise else pose[:2].copy()
            queue.append((t + delay, t, measured, pose[2] + (rng.normal(0.0, noise) if noise else 0.0)))
            next_pose += 1.0 / pose_rate
        while queue and queue[0][0] <= t + 1e-9:
            _, stamp, p, yaw = queue.pop(0)
            core.on_pose(0, stamp, p[0], p[1], yaw)
        out = []
        if t >= next_step - 1e-9 and core.robots[0].position is not None:
            u = (np.asarray(goal) - core.robots[0].position) / cfg.gain
            if dither:
                angle = rng.uniform(-np.pi, np.pi)
                u = u + dither * np.array([np.cos(angle), np.sin(angle)])
            out += core.on_offset(0, t, *np.clip(u, -1.0, 1.0))
            completion.append(core.completion())
            next_step += 0.1
        out += core.tick(t)
        for c in out:
            command = (c.linear, c.angular)
            commands.append((t, c))
        pose = diff_drive_step(pose, command[0], command[1], dt)
        t = round(t + dt, 6)
        times.append(t)
        poses.append(pose.copy())
    return np.array(times), np.array(poses), commands, completion


def seated_figures(cfg, seconds=10.0, dither=0.0):
    """(median |angular speed| rad/s, drift m, lowest completion) of a robot seated on its goal under 1 cm
    pose noise and a 75 ms delay, over `seconds`."""
    times, poses, commands, completion = goal_seeking_run(cfg, (0.5, 0.3, 0.7), (0.5, 0.3), seconds,
                                                          noise=0.01, delay=0.075, dither=dither)
    yaw = np.unwrap(poses[:, 2])
    angular = np.abs(np.diff(yaw)) / np.diff(times)
    return float(np.median(angular)), float(np.hypot(*(poses[-1, :2] - poses[0, :2]))), min(completion), commands


def test_a_seated_robot_under_pose_noise_holds_still():
    cfg = BridgeConfig(robots=1, mode="cmd_vel", assist=False)
    median_turn, drift, lowest, commands = seated_figures(cfg)
    assert median_turn < 0.05, f"median angular speed {median_turn:.3f} rad/s"
    assert drift < 0.02, f"drift {drift:.3f} m in 10 s"
    assert lowest == 1.0
    assert within_base_limits(cfg, commands)


def test_without_the_deadbands_the_same_robot_chases_the_noise():
    """The issue's old follower (1 mm arrival, no hysteresis): the seated robot turns toward every noisy
    pose, so the test above measures what the deadbands do."""
    cfg = BridgeConfig(robots=1, mode="cmd_vel", assist=False, arrive_tolerance=0.001, depart_tolerance=0.001,
                       heading_resume=1.0, goal_hold=0.0)
    median_turn, _, _, _ = seated_figures(cfg)
    assert median_turn > 0.05


def test_a_robot_held_on_its_goal_ignores_a_dithering_policy():
    """A policy that keeps giving a robot on its goal offsets of 0.7 in random directions: held on the goal
    (goal_hold) it stays still; without the hold the deadbands alone cannot keep it from turning."""
    held = BridgeConfig(robots=1, mode="cmd_vel", assist=False)
    median_turn, drift, lowest, commands = seated_figures(held, dither=0.7)
    assert median_turn < 0.05 and drift < 0.02 and lowest == 1.0, (median_turn, drift, lowest)
    assert within_base_limits(held, commands)
    free = dataclasses.replace(held, goal_hold=0.0)
    assert seated_figures(free, dither=0.7)[0] > 0.05


def test_a_robot_drives_onto_its_goal_within_the_base_limits():
    cfg = BridgeConfig(robots=1, mode="cmd_vel", assist=False)
    goal = (0.2, 0.8)
    times, poses, commands, completion = goal_seeking_run(cfg, (-0.8, -0.4, 2.5), goal, 20.0, noise=0.01,
                                                          delay=0.075, dither=0.3)
    assert np.hypot(*(poses[-1, :2] - goal)) < cfg.world.radius and completion[-1] == 1.0
    assert within_base_limits(cfg, commands)
    speed = np.hypot(*np.diff(poses[:, :2], axis=0).T) / np.diff(times)
    assert speed.max() <= cfg.max_wheel_speed + 1e-6


def test_arrival_and_heading_hysteresis_of_the_follower():
    from lgpf_robot_bridge.follower import Follower, FollowerConfig
    cfg = FollowerConfig()
    f = Follower(cfg)
    f.drive((0.0, 0.0, 0.0), (0.01, 0.0), 0.0)
    assert f.seated                                              # inside arrive_tolerance: seated
    for d in (0.03, 0.045, 0.02):                                # between the two thresholds: still seated
        assert f.drive((0.0, 0.0, 0.0), (d, 0.0), 0.0) == (0.0, 0.0) and f.seated
    f.drive((0.0, 0.0, 0.0), (0.06, 0.0), 0.01)
    assert not f.seated                                          # beyond depart_tolerance: it drives
    f = Follower(cfg)
    f.drive((0.0, 0.0, 0.0), (-1.0, 0.1), 0.0)                   # behind: turn on the spot
    assert f.turning
    f.drive((0.0, 0.0, 2.5), (-1.0, 0.1), 0.01)                  # error 0.54: below the threshold, above resume
    assert f.turning and f.unicycle()[0] == 0.0
    f.drive((0.0, 0.0, 2.9), (-1.0, 0.1), 0.02)                  # error 0.14 < heading_resume: drives
    assert not f.turning
    with pytest.raises(ValueError, match="hysteresis"):
        FollowerConfig(arrive_tolerance=0.05, depart_tolerance=0.02)
    with pytest.raises(ValueError, match="hysteresis"):
        FollowerConfig(heading_tolerance=0.5, heading_resume=0.8)


def test_pose_age_from_the_stamp_where_the_clocks_agree():
    from lgpf_robot_bridge.core import pose_time
    assert pose_time(99.9, 100.0, 1.0) == (99.9, True)          # the tracker's clock: its stamp dates the pose
    assert pose_time(100.01, 100.0, 1.0) == (100.0, True)       # a little ahead: skew, never a future pose
    assert pose_time(0.0, 100.0, 1.0) == (100.0, False)         # unstamped
    assert pose_time(5.0, 100.0, 1.0) == (100.0, False)         # another clock
    assert pose_time(99.9, 100.0, 0.0) == (100.0, False)        # tolerance 0: arrival always
    core = BridgeCore(BridgeConfig(robots=1, pose_timeout=0.5))
    assert core.on_pose(0, 10.0, 0.0, 0.0)
    assert not core.on_pose(0, 9.9, 1.0, 0.0)                   # older than the pose held: dropped
    assert core.reordered_poses == 1 and core.robots[0].position[0] == 0.0
    assert core.untracked(10.6) == [0]                          # its age counts from its stamp


@pytest.mark.parametrize("bad", [dict(robots=0), dict(mode="teleport"), dict(gain=-1.0),
                                 dict(halt_after=-0.1), dict(pose_timeout=0.0), dict(world={"radius": 5.0})])   # world: a WorldConfig
def test_bad_parameters_raise_readable_errors(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        BridgeConfig(**bad)


def test_one_robot_mode_tracks_every_robot_but_drives_its_own():
    core = BridgeCore(BridgeConfig(robots=3, robot_id=1, pose_timeout=0.5, command_timeout=0.5, assist=False,
                                   world=WorldConfig(observation="paper")))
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
    from lgpf_sim.world.sensed_observation import observe_sensed, sensed_obs_dim
    core = BridgeCore(BridgeConfig(robots=3, world=WorldConfig(observation="sensed", sensing_radius=1.0)))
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


def test_a_remembering_bridge_keeps_what_its_robots_saw_held_between_steps():
    from lgpf_sim.world.sensed_observation import sensed_layout
    core = BridgeCore(BridgeConfig(robots=2, world=WorldConfig(observation="sensed_memory", sensing_radius=1.0)))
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
    core.reconfigure(dataclasses.replace(core.cfg, world=core.world.replace(sensing_radius=0.9)))
    np.testing.assert_allclose(robot_0_free_goal(0.17, -0.6, 0.5), [1.1, 0.0], atol=1e-6)
    core.set_goals(goals + 0.01)    # new goals: nothing is remembered of the old ones
    np.testing.assert_allclose(robot_0_free_goal(0.2, -0.6, 0.5), [1.11, 0.01], atol=1e-6)


def test_the_goal_hold_lets_a_robot_go_for_a_robot_passing_by_and_for_new_goals():
    core = BridgeCore(BridgeConfig(robots=2, mode="cmd_vel", assist=False, halt_after=0.0, goal_release=0.0))
    core.set_goals([[0.0, 0.0], [2.0, 0.0]])
    core.on_pose(0, 0.0, 0.03, 0.0)
    core.on_pose(1, 0.0, 1.0, 1.0)
    core.on_offset(0, 0.0, 1.0, 0.0)
    assert core.robots[0].held_goal == 0 and np.allclose(core.robots[0].target, [0.03, 0.0])   # held still
    assert core.status(0.0)["held_on_goals"] == 1
    core.on_pose(1, 0.1, 0.35, 0.1)                       # robot 1, held on none, passes within 3R
    core.on_offset(0, 0.1, 1.0, 0.0)
    assert core.robots[0].held_goal is None and core.robots[0].target[0] > 0.2   # it follows its policy again
    core.on_pose(1, 0.2, 1.0, 1.0)
    core.on_offset(0, 0.2, 1.0, 0.0)
    assert core.robots[0].held_goal == 0
    core.set_goals([[0.0, 1.0], [2.0, 0.0]])               # new goals: nothing is held
    assert core.robots[0].held_goal is None
    core.on_offset(0, 0.3, 1.0, 0.0)
    assert core.robots[0].target[0] > 0.2


def test_the_goal_hold_lets_a_robot_go_that_its_policy_drives_off_and_holds_it_again_once_it_left():
    """goal_release: small offsets on a goal are held still; one of goal_release or more is followed (a swap an
    assigning actor makes), and the robot is not held on that goal again until it has left it (or new goals)."""
    core = BridgeCore(BridgeConfig(robots=2, mode="cmd_vel", assist=False, halt_after=0.0, goal_release=0.8))
    core.set_goals([[0.0, 0.0], [2.0, 0.0]])
    core.on_pose(0, 0.0, 0.03, 0.0)
    core.on_pose(1, 0.0, 1.0, 1.0)
    core.on_offset(0, 0.0, 0.6, 0.4)                      # |u| 0.72: the dithering a seated robot gets
    assert core.robots[0].held_goal == 0 and np.allclose(core.robots[0].target, [0.03, 0.0])
    core.on_offset(0, 0.1, -0.7, 0.6)                     # |u| 0.92: the policy drives it off its goal
    assert core.robots[0].held_goal is None and core.robots[0].released_goal == 0
    assert core.robots[0].target[0] < 0.0
    core.on_offset(0, 0.2, 0.1, 0.0)                      # still on that goal: not held on it again
    assert core.robots[0].held_goal is None and core.robots[0].target[0] > 0.03
    core.on_pose(0, 0.3, 0.5, 0.0)                        # it left (beyond 1.6 goal_hold) ...
    core.on_offset(0, 0.3, -0.1, 0.0)
    assert core.robots[0].released_goal is None
    core.on_pose(0, 0.4, 0.02, 0.0)                       # ... and came back: held again
    core.on_offset(0, 0.4, 0.1, 0.0)
    assert core.robots[0].held_goal == 0
    core.on_offset(0, 0.5, 0.9, 0.0)
    assert core.robots[0].released_goal == 0
    core.set_goals([[0.0, 0.0], [2.0, 0.0]])              # new goals: nothing is released either
    assert core.robots[0].released_goal is None
    with pytest.raises(ValueError, match="goal_release"):
        BridgeConfig(goal_release=-0.1)


def test_safety_sees_each_robot_where_its_last_pose_and_velocity_put_it_now():
    """Age-aware positions for the shield and the assist: a pose 0.3 s old of a robot moving at 1 m/s is
    0.3 m behind it; one older than pose_timeout is moved on for pose_timeout only."""
    core = BridgeCore(BridgeConfig(robots=2, robot_id=0, velocity_smoothing=1.0, pose_timeout=0.5))
    core.on_pose(1, 0.0, 0.0, 0.0)
    core.on_pose(1, 0.1, 0.1, 0.0)            # 1 m/s along x
    core.on_pose(0, 0.4, -1.0, 0.0)
    ids, pos, vel = core.tracked()
    now = core.predicted(ids, pos, vel, 0.4)
    np.testing.assert_allclose(now[list(ids).index(1)], [0.4, 0.0], atol=1e-9)
    np.testing.assert_allclose(now[list(ids).index(0)], [-1.0, 0.0], atol=1e-9)   # its pose is new
    late = core.predicted(ids, pos, vel, 5.0)
    np.testing.assert_allclose(late[list(ids).index(1)], [0.6, 0.0], atol=1e-9)


def approach_run(cfg, starts, aims, seconds=8.0, noise=0.01, delay=0.075, seed=0):
    """Robots behind the core in cmd_vel mode, each a base executing its commands exactly (the unicycle),
    tracked at 30 Hz with Gaussian noise and a delay; robot i's policy stand-in steers it at aims[i] (a
    point, or None: it sends nothing and stands still). Returns the closest two centres came, and the
    commands of every driven robot."""
    from lgpf_sim.world.diff_drive import diff_drive_step
    rng = np.random.default_rng(seed)
    core = BridgeCore(cfg)
    poses = np.array(starts, dtype=float)
    commands = {i: (0.0, 0.0) for i in range(len(poses))}
    sent = {i: [] for i in range(len(poses))}
    queue, closest, dt = [], math.inf, 0.01
    for step in range(int(round(seconds / dt))):
        t = step * dt
        if step % 3 == 0:    # ~30 Hz
            queue.append((t + delay, t, poses[:, :2] + rng.normal(0.0, noise, (len(poses), 2)), poses[:, 2].copy()))
        while queue and queue[0][0] <= t + 1e-9:
            _, stamp, xy, yaw = queue.pop(0)
            for i in range(len(poses)):
                core.on_pose(i, stamp, xy[i, 0], xy[i, 1], yaw[i])
        out = []
        if step % 10 == 0:
            for i, aim in enumerate(aims):
                if aim is not None and core.robots[i].position is not None:
                    u = np.clip((np.asarray(aim) - core.robots[i].position) / cfg.gain, -1.0, 1.0)
                    out += core.on_offset(i, t, *u)
        out += core.tick(t)
        for c in out:
            commands[c.robot] = (c.linear, c.angular)
            sent[c.robot].append((t, c))
        for i in range(len(poses)):
            poses[i] = diff_drive_step(poses[i], *commands[i], dt)
        d = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        closest = min(closest, float(d[np.triu_indices(len(poses), 1)].min()))
    return closest, {i: c for i, c in sent.items() if c}


@pytest.mark.parametrize("case", ["at a robot standing still", "head on", "crossing"])
def test_the_clearance_brake_keeps_a_diff_drive_robot_off_the_others(case):
    """What touched in MuJoCo (benchmarks/results/bench_mujoco_bridge.txt): a robot driving at full speed at
    one seated on its goal, which can only turn in place. The follower's clearance brake stops it short,
    under 1 cm pose noise and a 75 ms delay, within the base's limits; without the brake it touches."""
    starts, aims = {
        "at a robot standing still": ([(-1.2, 0.02, 0.0), (0.0, 0.0, 2.0)], [(0.6, 0.0), None]),
        "head on": ([(-1.0, 0.0, 0.0), (1.0, 0.03, math.pi)], [(1.5, 0.0), (-1.5, 0.0)]),
        "crossing": ([(-1.0, 0.0, 0.0), (0.0, -1.0, math.pi / 2)], [(1.5, 0.0), (0.0, 1.5)]),
    }[case]
    cfg = BridgeConfig(robots=2, mode="cmd_vel", assist=False, goal_hold=0.0)
    contact = 2 * cfg.world.radius
    closest, sent = approach_run(cfg, starts, aims)
    assert closest > contact + 0.01, f"closest centres {closest:.3f} m, contact at {contact}"
    for commands in sent.values():
        assert within_base_limits(cfg, commands)
    unbraked, _ = approach_run(dataclasses.replace(cfg, clearance=0.0), starts, aims)
    assert unbraked < contact


def test_the_clearance_brake_lets_a_robot_turn_and_drive_away():
    from lgpf_robot_bridge.follower import Follower, FollowerConfig
    f = Follower(FollowerConfig())
    ahead = [(0.34, 0.0)]                                          # inside contact + clearance, dead ahead
    assert f.clear_speed((0.0, 0.0, 0.0), ahead, contact=0.3) == 0.0
    assert f.clear_speed((0.0, 0.0, math.pi), ahead, contact=0.3) == math.inf    # behind it: free
    for k in range(30):
        f.drive((0.0, 0.0, 0.0), (0.5, 0.0), 0.01 * k, ahead, contact=0.3)
    assert f.unicycle()[0] == 0.0                                  # it does not close in
    for k in range(30):
        f.drive((0.0, 0.0, math.pi), (-0.5, 0.0), 0.3 + 0.01 * k, ahead, contact=0.3)
    assert f.unicycle()[0] > 0.1                                   # away from it, it drives
    with pytest.raises(ValueError, match="clearance"):
        FollowerConfig(clearance=-0.01)


# The standstill bench_mujoco_bridge.txt recorded (the letter E seed 1, assist off): robot 2 (here 0) held 0.350 m
# = 2R + clearance from robot 8 (here 1), which stands off its goal, its policy's offset pointing it at 161 deg,
# a way that passes robot 8 at 0.326 m; robot 8 lies 69 deg off that heading.
STALL_POSE = (-1.456, -1.021, math.radians(161.0))
STALL_OFFSET = (-0.893, 0.300)


def stall_start():
    bearing = STALL_POSE[2] + math.radians(69.0)
    other = np.array(STALL_POSE[:2]) + 0.350 * np.array([math.cos(bearing), math.sin(bearing)])
    return [STALL_POSE, (other[0], other[1], 0.5)]


def stall_run(cfg, seconds=10.0, noise=0.0, delay=0.0, seed=0):
    """The two robots behind the core in cmd_vel mode, bases executing the commands exactly, tracked at
    30 Hz with Gaussian noise and a delay; robot 0's policy stand-in sends the recorded offset at 10 Hz,
    robot 1 nothing (it stands). Returns (the closest the two centres came, robot 0's true poses, its
    commands)."""
    from lgpf_sim.world.diff_drive import diff_drive_step
    rng = np.random.default_rng(seed)
    core = BridgeCore(cfg)
    poses = np.array(stall_start(), dtype=float)
    command, sent, track, queue, closest, dt = (0.0, 0.0), [], [], [], math.inf, 0.01
    for step in range(int(round(seconds / dt))):
        t = step * dt
        if step % 3 == 0:
            xy = poses[:, :2] + (rng.normal(0.0, noise, (2, 2)) if noise else 0.0)
            queue.append((t + delay, t, xy, poses[:, 2].copy()))
        while queue and queue[0][0] <= t + 1e-9:
            _, stamp, xy, yaw = queue.pop(0)
            for i in range(2):
                core.on_pose(i, stamp, xy[i, 0], xy[i, 1], yaw[i])
        out = core.on_offset(0, t, *STALL_OFFSET) if step % 10 == 0 and core.robots[0].position is not None else []
        for c in out + core.tick(t):
            if c.robot == 0:
                command = (c.linear, c.angular)
                sent.append((t, c))
        poses[0] = diff_drive_step(poses[0], *command, dt)
        track.append(poses[0].copy())
        closest = min(closest, float(np.hypot(*(poses[0, :2] - poses[1, :2]))))
    return closest, np.array(track), sent


def test_the_brake_holds_the_recorded_standstill_where_the_other_robot_is_not_known_to_stand():
    """The stall itself: the brake leaves robot 0 no forward speed (robot 1 counts ahead, no gap beyond the
    clearance) and the heading error is too small to turn on the spot; told nothing of robot 1 standing,
    the follower commands a standstill."""
    from lgpf_robot_bridge.follower import Follower, FollowerConfig
    pose, other = stall_start()
    target = np.array(pose[:2]) + 0.2 * np.array(STALL_OFFSET)
    f = Follower(FollowerConfig())
    assert f.clear_speed(pose, [other[:2]], contact=0.3) < 1e-6
    for k in range(50):
        f.drive(pose, target, 0.01 * k, [other[:2]], contact=0.3)
    v, omega = f.unicycle()
    assert abs(v) < 1e-6 and abs(omega) < 0.02     # at most a slow turn onto the target it is already facing


@pytest.mark.parametrize("robot_id", [-1, 0])
@pytest.mark.parametrize("noise,delay", [(0.0, 0.0), (0.01, 0.075)])
def test_a_robot_held_by_a_standing_robot_escapes_round_it(noise, delay, robot_id):
    """Behind the core, robot 1 stands: robot 0 turns on the spot to the tangent of robot 1's clearance
    circle, drives round it and goes on past it, never nearer than contact + 1 cm, within the base's limits,
    without and with 1 cm pose noise + 75 ms delay; both where one bridge drives both robots (robot 1 stands:
    commanded nothing) and on robot 0's own host (robot_id 0: robot 1 stands by its tracked poses alone)."""
    from lgpf_sim.world.config import deployed_world
    cfg = BridgeConfig(robots=2, mode="cmd_vel", assist=False, goal_hold=0.0, world=deployed_world(),
                       robot_id=robot_id)
    contact = 2 * cfg.world.radius
    for seed in range(3 if noise else 1):
        closest, track, sent = stall_run(cfg, noise=noise, delay=delay, seed=seed)
        assert closest > contact + 0.01, f"seed {seed}: closest centres {closest:.3f} m, contact at {contact}"
        assert within_base_limits(cfg, sent)
        heading = np.array([math.cos(STALL_POSE[2]), math.sin(STALL_POSE[2])])
        other = np.array(stall_start()[1][:2])
        gone = (track[-1, :2] - other) @ heading
        assert gone > 0.5, f"seed {seed}: robot 0 ended {gone:.3f} m past robot 1 along its way (a standstill)"
        if not noise and robot_id < 0:   # held exactly at the clearance, it turns on the spot first
            first = next(c for _, c in sent if c.linear or c.angular)
            assert abs(first.linear) < 1e-9 and abs(first.angular) > 0


def test_a_robot_whose_target_lies_within_a_standing_robots_clearance_stands():
    """A target just short of a standing robot, inside its clearance ring, is one the brake would never let
    the robot reach: the follower does not escape (it would spin round on the spot), it stands."""
    from lgpf_robot_bridge.follower import Follower, FollowerConfig
    f = Follower(FollowerConfig())
    other = [(0.35, 0.0)]                      # 2R + clearance ahead, standing
    for k in range(300):
        v, omega = f.drive((0.0, 0.0, 0.0), (0.04, 0.0), 0.01 * k, other, contact=0.3, standing=[True])
    assert f.escaping is None and abs(v) < 1e-6 and abs(omega) < 1e-6


def test_a_tracked_robot_counts_as_standing_through_pose_noise_and_not_while_it_creeps():
    """In one-robot mode the others stand by their tracked poses: one standing still under 1 cm pose noise
    at 30 Hz counts as standing after STANDING_TIME on nearly every tick (its finite-difference speed does
    not), and one creeping at 5 cm/s never does."""
    from lgpf_robot_bridge.core import STANDING_TIME
    rng = np.random.default_rng(3)
    for speed, wanted in ((0.0, True), (0.05, False)):
        core = BridgeCore(BridgeConfig(robots=2, robot_id=0, mode="cmd_vel"))
        ticks = []
        for k in range(300):
            t = k / 30.0
            xy = np.array([speed * t, 0.0]) + rng.normal(0.0, 0.01, 2)
            core.on_pose(1, t, *xy)
            if t > STANDING_TIME + 1.0:
                ticks.append(core._standing(1, core.robots[1], t))
        share = float(np.mean(ticks))
        assert (share > 0.95) if wanted else (share == 0.0), f"{speed} m/s: standing on {share:.0%} of ticks"



def test_a_robot_whose_policy_went_silent_is_planned_for_by_no_one():
    """Robot 1 stands off both goals, farther from each than robot 0. Heard, it counts in robot 0's assignment,
    which gives robot 0 the far goal (the sum of squared distances is least so); once its policy has been silent
    for the base's loss_timeout (its host cut off: the base re-plans without it) it is an obstacle that no robot
    plans a goal for, and robot 0's goal is the near one; a shorter silence (a lost burst) leaves it in. Heard
    again, it counts once heard for the base's return_time."""
    from lgpf_sim.world.assignment import UNPLANNED_AFTER, UNPLANNED_RETURN
    goals = np.array([[0.0, 0.0], [2.5, 0.0]])
    core = BridgeCore(BridgeConfig(robots=2, robot_id=0, command_timeout=0.5))
    assert core.observer.kind.assigns
    core.set_goals(goals)
    slot = core.observer.kind.slots(core.world.k_nearest)["free_rel"]

    def goal_of_robot_0(t, peer_speaks):
        core.on_pose(0, t, 0.5, 0.0)
        core.on_pose(1, t, -1.0, 0.0)
        if peer_speaks:
            core.on_peer_offset(1, t)
        core.on_offset(0, t, 0.0, 0.0)
        ids, obs = core.observations(t)
        target = np.array([0.5, 0.0]) + obs[list(ids).index(0), slot]
        return int(np.argmin(np.hypot(*(goals - target).T)))

    assert [goal_of_robot_0(t, True) for t in np.arange(0.0, 1.0, 0.1)][-1] == 1
    heard_at = 0.9
    after = {round(t - heard_at, 1): goal_of_robot_0(t, False) for t in np.arange(1.0, 5.0, 0.1)}
    assert {g for s, g in after.items() if s < UNPLANNED_AFTER - 0.05} == {1}
    assert {g for s, g in after.items() if s > UNPLANNED_AFTER + 0.05} == {0}
    back = {round(t - 5.0, 1): goal_of_robot_0(t, True) for t in np.arange(5.0, 8.0, 0.1)}   # heard again
    assert {g for s, g in back.items() if s < UNPLANNED_RETURN - 0.05} == {0}
    assert {g for s, g in back.items() if s > UNPLANNED_RETURN + 0.05} == {1}


def test_a_robot_never_heard_is_planned_for():
    """Before a robot's policy first answers (every robot, before the first goals' answers; a host still starting)
    it counts as a member: only a robot heard and then silent is left out."""
    goals = np.array([[0.0, 0.0], [2.5, 0.0]])
    core = BridgeCore(BridgeConfig(robots=2, robot_id=0))
    core.set_goals(goals)
    slot = core.observer.kind.slots(core.world.k_nearest)["free_rel"]
    for t in np.arange(0.0, 6.0, 0.1):
        core.on_pose(0, t, 0.5, 0.0)
        core.on_pose(1, t, -1.0, 0.0)
        core.on_offset(0, t, 0.0, 0.0)
        ids, obs = core.observations(t)
        target = np.array([0.5, 0.0]) + obs[list(ids).index(0), slot]
        assert int(np.argmin(np.hypot(*(goals - target).T))) == 1, t
