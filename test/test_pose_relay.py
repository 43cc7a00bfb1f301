"""The pose relay (lgpf_robot_bridge.relay, pose_relay_node): each robot gets its own pose and the robots
within reach, with their ages and whether their policy speaks; a one-robot bridge with poses_from relay
tracks, observes and commands its robot from those tables alone, over real DDS."""
import math

import numpy as np
import pytest
import yaml
from conftest import wait_for
from helpers import Probe, goals_msg, node_cmd, qos

from lgpf_robot_bridge.relay import COLUMNS, LABEL, PoseRelay, RelayConfig, decode


def test_rows_hold_the_robot_first_then_the_current_robots_within_reach():
    relay = PoseRelay(RelayConfig(robots=4, reach=2.0, pose_timeout=0.5, command_timeout=0.5))
    relay.on_pose(0, 10.0, 0.0, 0.0, 0.1)
    relay.on_pose(1, 10.2, 1.5, 0.0, 0.2)
    relay.on_pose(2, 10.3, 5.0, 0.0, 0.3)       # beyond reach of 0 and 1
    relay.on_pose(3, 9.0, 0.5, 0.0, 0.0)        # too old at t = 10.4: not relayed, gets no table
    relay.on_pose(1, 10.1, 9.0, 9.0, 0.0)       # older than the pose held: ignored
    relay.on_offset(1, 10.3)
    relay.on_offset(0, 9.5)                      # 0.9 s before: silent
    rows = relay.rows(10.4)
    assert sorted(rows) == [0, 1, 2]
    assert rows[0].dtype == np.float32 and rows[0].shape == (2, len(COLUMNS))
    np.testing.assert_allclose(rows[0], [[0, 0, 0, 0.1, 0.4, 0], [1, 1.5, 0, 0.2, 0.2, 1]], atol=1e-6)
    assert rows[1][:, 0].tolist() == [1, 0] and rows[2][:, 0].tolist() == [2]
    every = PoseRelay(RelayConfig(robots=2))     # reach inf: every current robot
    every.on_pose(0, 0.0, -2.9, -2.9, 0.0)
    every.on_pose(1, 0.0, 2.9, 2.9, 0.0)
    assert every.rows(0.1)[0][:, 0].tolist() == [0, 1]


def test_decode_and_bad_tables():
    table = np.array([[3, 1.0, 2.0, 0.5, 0.05, 1], [0, -1.0, 0.0, 0.0, 0.0, 0]], np.float32)
    assert decode(table.ravel()) == [(3, 1.0, 2.0, 0.5, pytest.approx(0.05), True), (0, -1.0, 0.0, 0.0, 0.0, False)]
    with pytest.raises(ValueError, match="whole rows"):
        decode(table.ravel()[:-1])
    with pytest.raises(ValueError, match="not a robot id"):
        decode([1.5, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="reach"):
        RelayConfig(robots=2, reach=0.0)


def test_relay_and_a_bridge_reading_it(ros_domain, processes, tmp_path):
    from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, TwistStamped
    from std_msgs.msg import Float32MultiArray

    params = tmp_path / "relay_test.yaml"
    # a 4 m sensing radius: at the shipped 8 m every robot of the 6 m arena is within reach of every other
    swarm = {"robots": 3, "relay_rate": 20.0, "sensing_radius": 4.0}
    params.write_text(yaml.safe_dump({"/**": {"ros__parameters": swarm},
                                      "/robot_0/bridge_node": {"ros__parameters": {
                                          "robots": 3, "poses_from": "relay", "gain": 0.5, "assist": False}}}))
    relay = processes.start(node_cmd("lgpf_robot_bridge.pose_relay_node", "--params-file", str(params)),
                            name="pose_relay")
    bridge = processes.start(node_cmd("lgpf_robot_bridge.bridge_node", "--params-file", str(params),
                                      "-r", "__ns:=/robot_0"), name="bridge_node")
    probe = Probe()
    try:
        poses = [(2.5, -2.5), (1.5, -2.5), (-2.5, 2.5)]    # robot_2 is 7.1 m from robot_0: beyond 4 + 0.5
        pose_pubs = [probe.node.create_publisher(PoseStamped, f"/robot_{i}/pose", qos(best_effort=True, depth=1))
                     for i in range(3)]
        peer = probe.node.create_publisher(TwistStamped, "/robot_1/velocity_offset", qos(best_effort=True, depth=1))
        own = probe.node.create_publisher(TwistStamped, "/robot_0/velocity_offset", qos(best_effort=True, depth=1))

        def tick():
            for pub, (x, y) in zip(pose_pubs, poses):
                msg = PoseStamped()
                msg.header.frame_id = "world"
                msg.pose.position.x, msg.pose.position.y = x, y
                msg.pose.orientation.w = 1.0
                pub.publish(msg)
            peer.publish(TwistStamped())
        probe.node.create_timer(0.05, tick)
        goals_pub = probe.node.create_publisher(PoseArray, "/lgpf/goals", qos(latched=True, depth=1))
        tables = probe.record(Float32MultiArray, "/robot_0/neighbours", qos(best_effort=True))
        obs = probe.record(Float32MultiArray, "/robot_0/observation", qos(best_effort=True))
        targets = probe.record(PointStamped, "/robot_0/target_position", qos())
        wait_for(lambda: (relay.poll() is not None or bridge.poll() is not None)
                 or any(r[1][5] > 0.5 for r in [decode_rows(m) for _, m in tables] if len(r) > 1),
                 60, message="robot_0's table with robot_1 speaking")
        assert relay.poll() is None and bridge.poll() is None, processes.log(relay) + processes.log(bridge)
        _, msg = tables[-1]
        assert [d.label for d in msg.layout.dim][-1] == LABEL
        rows = decode_rows(msg)
        assert rows[:, 0].tolist() == [0, 1]                     # itself first, robot_2 beyond reach
        np.testing.assert_allclose(rows[:, 1:3], poses[:2], atol=1e-6)
        assert all(0 <= age <= 0.5 for age in rows[:, 4])

        goals_pub.publish(goals_msg([(2.5, -2.5), (2.0, 2.0), (-2.0, 0.0)]))
        wait_for(lambda: obs or bridge.poll() is not None, 60, message="an observation from the relayed poses")
        wait_for(lambda: own.get_subscription_count() or bridge.poll() is not None, 30, message="the bridge's offsets")
        own.publish(TwistStamped(twist=offset(-1.0, 0.5)))
        wait_for(lambda: targets or bridge.poll() is not None, 30, message="a target from the relayed pose")
        assert bridge.poll() is None, processes.log(bridge)
        move = targets[0][1].point
        assert math.isclose(move.x, 2.5 - 0.5, abs_tol=1e-5) and math.isclose(move.y, -2.5 + 0.5 * 0.5, abs_tol=1e-5)
    finally:
        probe.close()


def decode_rows(msg):
    return np.asarray(msg.data, dtype=np.float32).reshape(-1, len(COLUMNS))


def offset(ux, uy):
    from geometry_msgs.msg import Twist
    twist = Twist()
    twist.linear.x, twist.linear.y = ux, uy
    return twist
