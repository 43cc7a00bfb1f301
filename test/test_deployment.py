"""Per-robot deployment on one host with real nodes over DDS (lgpf_bringup.deployment): the base host's
processes (synth node, formation node, the sim node standing in for diff-drive robots and the tracker)
and, for each robot, its own policy node and one-robot bridge. A prompt is formed; one robot's processes
die: the synth node reports it lost on /diagnostics and re-plans the shape for the robots still live,
which form it; the robot's processes start again: back to K goals, formed again. Times are printed
(benchmarks and docs/DEPLOYMENT.md carry the measured figures)."""
import os
import time

import pytest
from conftest import wait_for
from helpers import Probe, diag_values, qos, seeded_config

from lgpf_bringup.processes import node_commands
from lgpf_bringup.deployment import base_host_nodes, robot_host_nodes

ROBOTS = 5
LOSS_TIMEOUT = 2.0


class SwarmWatch:
    """The test's view of the swarm: goals, completion and diagnostics as they arrive."""

    def __init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseArray
        from std_msgs.msg import Float32, String
        self.probe = Probe("deployment_probe")
        self.goals = self.probe.record(PoseArray, "/lgpf/goals", qos(latched=True, depth=1))
        self.completion = self.probe.record(Float32, "/lgpf/completion", qos(), keep=5000)
        self.diagnostics = self.probe.record(DiagnosticArray, "/diagnostics", qos(), keep=5000)
        self.prompt_pub = self.probe.node.create_publisher(String, "/lgpf/prompt", qos())

    def status(self, prefix, hardware_id=None, since=0.0):
        """The newest status values of the named node (after since), or None."""
        with self.probe.lock:
            items = list(self.diagnostics)
        for t, msg in reversed(items):
            if t < since:
                break
            for s in msg.status:
                if s.name.startswith(prefix) and (hardware_id is None or s.hardware_id == hardware_id):
                    return diag_values(msg, s.name)
        return None

    def goal_count(self, since=0.0):
        with self.probe.lock:
            fresh = [m for t, m in self.goals if t >= since]
        return len(fresh[-1].poses) if fresh else None

    def formed_at(self, since, threshold=0.95):
        """Arrival time of the first completion report >= threshold after since (None before)."""
        with self.probe.lock:
            return next((t for t, m in self.completion if t >= since and m.data >= threshold), None)


def test_robots_on_their_own_processes_form_degrade_and_recover(ros_domain, processes, tmp_path):
    config = seeded_config(tmp_path)
    logs = tmp_path / "logs"
    logs.mkdir()
    base = base_host_nodes(ROBOTS, config, synth={"loss_timeout": LOSS_TIMEOUT})
    robots = {i: robot_host_nodes(i, ROBOTS, config) for i in range(ROBOTS)}

    def start(nodes):
        return [processes.start(argv, name=label) for label, argv in node_commands(nodes, logs)]

    running = {"base": start(base), **{i: start(nodes) for i, nodes in robots.items()}}
    watch = SwarmWatch()
    try:
        def every_robot_up(since=0.0):
            return all(watch.status("lgpf_robot_bridge", f"/robot_{i}/bridge_node", since)
                       and watch.status(f"lgpf_policy robot_{i}", since=since) for i in range(ROBOTS))
        wait_for(lambda: every_robot_up() and watch.status("lgpf_formation") and watch.status("lgpf_pattern_synth")
                 and watch.prompt_pub.get_subscription_count() >= 1, timeout=180,
                 message="every robot's policy and bridge, the formation and synth nodes on /diagnostics")
        bridge = watch.status("lgpf_robot_bridge", "/robot_3/bridge_node")
        assert bridge["robot_id"] == "3" and bridge["robots"] == str(ROBOTS)

        from std_msgs.msg import String
        t0 = time.monotonic()
        watch.prompt_pub.publish(String(data="a circle"))
        wait_for(lambda: watch.goal_count(t0) == ROBOTS, timeout=30, message=f"{ROBOTS} goals")
        formed = wait_for(lambda: watch.formed_at(t0), timeout=180, message="the circle formed by the robots")
        print(f"\nK = {ROBOTS} one robot per process pair: circle formed in {formed - t0:.1f} s")

        # robot 2's host dies: its policy and its bridge
        t_loss = time.monotonic()
        for proc in running.pop(2):
            processes.stop(proc)
        lost = wait_for(lambda: (s := watch.status("lgpf_pattern_synth", since=t_loss)) and s["lost_robots"] == "robot_2"
                        and s, timeout=30, message="the synth node reporting robot_2 lost")
        assert lost["live_robots"] == str(ROBOTS - 1) and "re-planned" in lost["_message"], lost
        t_detect = time.monotonic()
        wait_for(lambda: watch.goal_count(t_loss) == ROBOTS - 1, timeout=30, message=f"{ROBOTS - 1} goals")
        t_replan = time.monotonic()
        reformed = wait_for(lambda: watch.formed_at(t_replan), timeout=180,
                            message=f"the circle re-formed by {ROBOTS - 1} robots")
        print(f"robot_2 lost: reported after {t_detect - t_loss:.1f} s, re-planned after {t_replan - t_loss:.1f} s, "
              f"re-formed {reformed - t_loss:.1f} s after the loss")

        # it comes back: K goals again, formed again
        t_back = time.monotonic()
        running[2] = start(robots[2])
        wait_for(lambda: (s := watch.status("lgpf_pattern_synth", since=t_back)) and s["lost_robots"] == ""
                 and watch.goal_count(t_back) == ROBOTS, timeout=120, message="robot_2 live again, K goals")
        t_k = time.monotonic()
        back = wait_for(lambda: watch.formed_at(t_k), timeout=180, message=f"the circle formed by {ROBOTS} robots again")
        print(f"robot_2 back: K goals {t_k - t_back:.1f} s after its restart, formed {back - t_back:.1f} s after it")
        for procs in running.values():
            assert all(p.poll() is None for p in procs), [processes.log(p)[-2000:] for p in procs if p.poll() is not None]
    finally:
        watch.probe.close()


def test_discovery_default_is_the_base_server_where_dds_leaves_the_host():
    from lgpf_bringup.deployment import discovery_mode
    assert discovery_mode(None, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}) == "server"
    assert discovery_mode(None, {}) == "server"            # unset: Jazzy's SUBNET
    assert discovery_mode(None, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "localhost"}) == "simple"
    assert discovery_mode(None, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}) == "simple"
    assert discovery_mode("simple", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}) == "simple"
    with pytest.raises(ValueError, match="discovery must be one of server, simple"):
        discovery_mode("multicast", {})


@pytest.mark.parametrize("text, locator", [("10.0.0.1", "10.0.0.1:11811"), ("10.0.0.1:7400", "10.0.0.1:7400"),
                                           ("base-1.field.lan", "base-1.field.lan:11811")])
def test_the_base_address_becomes_a_discovery_server_locator(text, locator):
    from lgpf_bringup.deployment import client_environment, server_locator
    assert server_locator(text) == locator
    assert client_environment(locator) == {"ROS_DISCOVERY_SERVER": locator}


@pytest.mark.parametrize("text, why", [("10.0.0.1:0", "port"), ("10.0.0.1:65536", "port"), ("10.0.0.1:x", "port"),
                                       ("10.0.0.300", "IPv4"), ("a b", "IPv4"), ("", "IPv4")])
def test_a_bad_base_address_is_refused_with_the_reason(text, why):
    from lgpf_bringup.deployment import server_locator
    with pytest.raises(ValueError, match=why):
        server_locator(text)


def test_the_discovery_server_listens_on_loopback_only_where_dds_stays_on_this_machine():
    from lgpf_bringup.deployment import discovery_server_command
    from lgpf_bringup.discovery_server import lease_s
    from lgpf_bringup.deployment import server_profile
    local = discovery_server_command(11900, {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    field = discovery_server_command(11900, {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert local[local.index("--address") + 1] == "127.0.0.1" and field[field.index("--address") + 1] == "0.0.0.0"
    assert "11900" in local and lease_s(server_profile()) > 0
    with pytest.raises(ValueError, match="not on PATH"):
        discovery_server_command(11900, {"PATH": "/nonexistent"})


def test_the_discovery_server_starts_after_its_lease_and_stops_with_status_0(tmp_path):
    import signal
    import subprocess
    from lgpf_bringup.deployment import discovery_server_command
    port = 20000 + int(os.environ["ROS_DOMAIN_ID"])
    argv = discovery_server_command(port, {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    for wait_for_server in (False, True):
        log = tmp_path / f"server-{wait_for_server}.log"
        with open(log, "w") as out:
            proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            wait_for(lambda: ("Server is running" if wait_for_server else "after its lease") in log.read_text(),
                     timeout=60, message=f"the discovery server's log: {log.read_text()}")
            os.killpg(proc.pid, signal.SIGINT)
            assert proc.wait(timeout=30) == 0, log.read_text()
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        assert ("Server is running" in log.read_text()) == wait_for_server, log.read_text()
