"""The shield enabled in the graph: `shield: true` on the sim node (over real DDS) and on the bridge
core keeps a head-on pair at least 2R apart; the same run without it collides."""
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped

from conftest import PYTHON, wait_for
from helpers import BEST_EFFORT, Probe
from lgpf_robot_bridge.core import BridgeConfig, BridgeCore

R = 0.15


@pytest.mark.parametrize("shield", [False, True])
def test_sim_node_shield_keeps_a_head_on_pair_apart(ros_domain, processes, shield):
    sim = processes.start([PYTHON, "-m", "lgpf_sim.node.sim_node", "--ros-args", "-p", "robots:=2",
                           "-p", "start_positions:=[-1.0, 0.0, 1.0, 0.0]", "-p", "rate_factor:=2.0",
                           "-p", f"shield:={'true' if shield else 'false'}"], name="sim_node")
    probe = Probe()
    try:
        latest = {}
        distances = []
        pubs = [probe.publisher(f"/robot_{i}/velocity_offset", TwistStamped, BEST_EFFORT) for i in range(2)]

        def on_pose(i):
            def callback(msg):
                latest[i] = (msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                             np.array([msg.pose.position.x, msg.pose.position.y]))
                if len(latest) == 2:
                    distances.append((latest[0][0], float(np.linalg.norm(latest[0][1] - latest[1][1]))))
                    # each robot's "policy": full throttle at the other one
                    d = latest[1 - i][1] - latest[i][1]
                    u = d / max(np.abs(d).max(), 1e-9)
                    out = TwistStamped()
                    out.twist.linear.x, out.twist.linear.y = float(u[0]), float(u[1])
                    pubs[i].publish(out)
            return callback
        for i in range(2):
            probe.subscribe(f"/robot_{i}/pose", PoseStamped, BEST_EFFORT, callback=on_pose(i))
        # with the shield: 6 s of simulated time; without: until they collide (or 20 s, a failure)
        horizon = 6.0 if shield else 20.0
        wait_for(lambda: distances and (distances[-1][0] >= horizon or not shield and distances[-1][1] < 2 * R)
                 or sim.poll() is not None, timeout=90, message=f"{horizon:g} s of simulated time")
        assert sim.poll() is None, processes.log(sim)
        closest = min(d for _, d in distances)
        if shield:
            assert closest >= 2 * R, f"closest approach {closest:.3f} < 2R with the shield on"
        else:
            assert closest < 2 * R, "without the shield this command collides (the test can fail)"
    finally:
        probe.close()


@pytest.mark.parametrize("mode", ["target_position", "cmd_vel"])
def test_bridge_shield_keeps_position_controlled_robots_apart(mode):
    # robots that reach each target before the halt (position control): the worst case for the bridge
    closest = {}
    for shield in (False, True):
        core = BridgeCore(BridgeConfig(robots=3, shield=shield, mode=mode))
        pos = {0: np.array([-0.6, 0.0]), 1: np.array([0.6, 0.05]), 2: np.array([0.0, 0.7])}
        t, closest[shield] = 0.0, np.inf
        for _ in range(40):
            for i in pos:
                core.on_pose(i, t, *pos[i])
            for i in pos:
                d = np.mean([pos[j] for j in pos if j != i], axis=0) - pos[i]
                if core.on_offset(i, t, *(d / max(np.abs(d).max(), 1e-9))):
                    pos[i] = core.robots[i].target.copy()   # target_position, or cmd_vel's goal point
            t += 0.1
            closest[shield] = min(closest[shield], min(np.linalg.norm(pos[a] - pos[b])
                                                       for a in pos for b in pos if a < b))
    assert closest[False] < 2 * R
    assert closest[True] >= 2 * R


def test_bridge_shield_treats_a_stale_robot_as_an_obstacle():
    # robot 1's policy is gone (no offsets): robot 0 must stop short of it on its own
    core = BridgeCore(BridgeConfig(robots=2, shield=True))
    pos = [np.array([-0.6, 0.0]), np.array([0.0, 0.0])]
    t = 0.0
    for _ in range(30):
        core.on_pose(0, t, *pos[0])
        core.on_pose(1, t, *pos[1])
        for c in core.on_offset(0, t, 1.0, 0.0):
            pos[0] = np.array([c.x, c.y])
        t += 0.1
    assert np.linalg.norm(pos[0] - pos[1]) >= 2 * R
    assert pos[0][0] > -0.35   # and it did advance up to the gap
